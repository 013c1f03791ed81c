using System;

namespace Embody.Client
{
    // A rotation quaternion, components in wire order x, y, z, w (glTF, WebXR, Unity and Godot all
    // store them in this order). The algebra (Hamilton product, v' = q v q*) is the same in every
    // engine; only what the axes mean differs, which UnityConventions handles.
    public struct Quat : IEquatable<Quat>
    {
        public float X, Y, Z, W;

        public Quat(float x, float y, float z, float w)
        {
            X = x;
            Y = y;
            Z = z;
            W = w;
        }

        public static readonly Quat Identity = new Quat(0f, 0f, 0f, 1f);

        // Rotation by angleRad about axis (normalised here), right-hand rule in a right-handed
        // space; in a left-handed space (Unity) the same numbers turn the other way as seen.
        public static Quat FromAxisAngle(Vec3 axis, double angleRad)
        {
            double length = axis.Length;
            double s = Math.Sin(angleRad / 2) / length;
            return new Quat((float)(axis.X * s), (float)(axis.Y * s), (float)(axis.Z * s),
                            (float)Math.Cos(angleRad / 2));
        }

        // a * b: first b, then a (as GLM, Unity and Godot compose).
        public static Quat operator *(Quat a, Quat b)
        {
            double ax = a.X, ay = a.Y, az = a.Z, aw = a.W, bx = b.X, by = b.Y, bz = b.Z, bw = b.W;
            return new Quat((float)(aw * bx + ax * bw + ay * bz - az * by),
                            (float)(aw * by - ax * bz + ay * bw + az * bx),
                            (float)(aw * bz + ax * by - ay * bx + az * bw),
                            (float)(aw * bw - ax * bx - ay * by - az * bz));
        }

        // Rotates v by this quaternion (assumed unit).
        public Vec3 Rotate(Vec3 v)
        {
            // v + 2w (u × v) + 2 u × (u × v), u the vector part, in double.
            double ux = X, uy = Y, uz = Z, w = W;
            double tx = 2 * (uy * v.Z - uz * v.Y);
            double ty = 2 * (uz * v.X - ux * v.Z);
            double tz = 2 * (ux * v.Y - uy * v.X);
            return new Vec3((float)(v.X + w * tx + (uy * tz - uz * ty)),
                            (float)(v.Y + w * ty + (uz * tx - ux * tz)),
                            (float)(v.Z + w * tz + (ux * ty - uy * tx)));
        }

        public Quat Conjugate => new Quat(-X, -Y, -Z, W);

        public double Norm => Math.Sqrt((double)X * X + (double)Y * Y + (double)Z * Z + (double)W * W);

        public Quat Normalized
        {
            get
            {
                double n = Norm;
                return new Quat((float)(X / n), (float)(Y / n), (float)(Z / n), (float)(W / n));
            }
        }

        public bool IsFinite => Vec3.IsFiniteFloat(X) && Vec3.IsFiniteFloat(Y) &&
                                Vec3.IsFiniteFloat(Z) && Vec3.IsFiniteFloat(W);

        // The angle of the rotation taking a to b, radians in [0, π] (q and −q are the same).
        public static double AngleBetween(Quat a, Quat b)
        {
            double dot = Math.Abs((double)a.X * b.X + (double)a.Y * b.Y + (double)a.Z * b.Z +
                                  (double)a.W * b.W) / (a.Norm * b.Norm);
            return 2 * Math.Acos(Math.Min(1.0, dot));
        }

        public bool Equals(Quat o) => X == o.X && Y == o.Y && Z == o.Z && W == o.W;
        public override bool Equals(object o) => o is Quat && Equals((Quat)o);
        public override int GetHashCode() =>
            X.GetHashCode() ^ (Y.GetHashCode() * 397) ^ (Z.GetHashCode() * 7919) ^ (W.GetHashCode() * 31);
        public override string ToString() => FormattableString.Invariant($"({X}, {Y}, {Z}, {W})");
    }
}
