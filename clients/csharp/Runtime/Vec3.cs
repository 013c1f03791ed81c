using System;

namespace Embody.Client
{
    // A 3-vector of float, as on the wire (f32). No engine types, so the library builds for Unity,
    // Godot .NET and plain .NET alike; convert at the edge (UnityConventions, docs/conventions.md).
    public struct Vec3 : IEquatable<Vec3>
    {
        public float X, Y, Z;

        public Vec3(float x, float y, float z)
        {
            X = x;
            Y = y;
            Z = z;
        }

        public static readonly Vec3 Zero = new Vec3(0f, 0f, 0f);

        public static Vec3 operator +(Vec3 a, Vec3 b) => new Vec3(a.X + b.X, a.Y + b.Y, a.Z + b.Z);
        public static Vec3 operator -(Vec3 a, Vec3 b) => new Vec3(a.X - b.X, a.Y - b.Y, a.Z - b.Z);
        public static Vec3 operator -(Vec3 a) => new Vec3(-a.X, -a.Y, -a.Z);
        public static Vec3 operator *(Vec3 a, float s) => new Vec3(a.X * s, a.Y * s, a.Z * s);

        public static float Dot(Vec3 a, Vec3 b) => a.X * b.X + a.Y * b.Y + a.Z * b.Z;

        public static Vec3 Cross(Vec3 a, Vec3 b) =>
            new Vec3(a.Y * b.Z - a.Z * b.Y, a.Z * b.X - a.X * b.Z, a.X * b.Y - a.Y * b.X);

        public float Length => (float)Math.Sqrt((double)X * X + (double)Y * Y + (double)Z * Z);

        public static float Distance(Vec3 a, Vec3 b) => (a - b).Length;

        public bool IsFinite => IsFiniteFloat(X) && IsFiniteFloat(Y) && IsFiniteFloat(Z);

        internal static bool IsFiniteFloat(float v) => !float.IsNaN(v) && !float.IsInfinity(v);

        public bool Equals(Vec3 o) => X == o.X && Y == o.Y && Z == o.Z;
        public override bool Equals(object o) => o is Vec3 && Equals((Vec3)o);
        public override int GetHashCode() => X.GetHashCode() ^ (Y.GetHashCode() * 397) ^ (Z.GetHashCode() * 7919);
        public override string ToString() => FormattableString.Invariant($"({X}, {Y}, {Z})");
    }
}
