using System.Collections.Generic;

namespace Embody.Client
{
    // The humanoid bone each of the 22 joints drives, by wire index. The wire's joint names are
    // VRM 1.0's (Wire.JointNames; VRM 0.x uses the same names for these 22 bones). PascalNames are
    // the names of Unity's HumanBodyBones members and of Godot's SkeletonProfileHumanoid bones, so
    // either rig is driven by name: (HumanBodyBones)Enum.Parse(typeof(HumanBodyBones), name) in
    // Unity, skeleton.FindBone(name) on a Godot skeleton retargeted to the humanoid profile.
    public static class HumanoidBones
    {
        // VRM humanoid bone names (VRM 1.0 "humanoid.humanBones" keys), wire order.
        public static IReadOnlyList<string> VrmNames => Wire.JointNames;

        // Unity HumanBodyBones / Godot SkeletonProfileHumanoid names, wire order.
        public static readonly IReadOnlyList<string> PascalNames = MakePascal();

        // The wire index of a VRM bone name, or -1 (a VRM bone Embody does not drive, e.g. a finger).
        public static int IndexOfVrm(string vrmName) => WireText.IndexOf(Wire.JointNames, vrmName);

        private static string[] MakePascal()
        {
            var names = new string[Wire.JointCount];
            for (int i = 0; i < names.Length; ++i)
                names[i] = char.ToUpperInvariant(Wire.JointNames[i][0]) + Wire.JointNames[i].Substring(1);
            return names;
        }
    }
}
