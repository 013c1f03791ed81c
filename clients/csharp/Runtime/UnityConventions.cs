namespace Embody.Client
{
    // The wire's space (OpenXR STAGE / glTF: right-handed, +Y up, +X right, −Z forward) to Unity's
    // (left-handed, +Y up, +X right, +Z forward) and back. docs/conventions.md ("Unity") derives
    // every line here. Two reflections are involved, and they differ:
    //   S = diag(1, 1, −1) maps world space (and a device's own frame: an identity HMD looks down
    //     −Z on the wire and down +Z in Unity);
    //   M = diag(−1, 1, 1) maps an avatar's model space: the rest pose faces +Z in both, but the
    //     avatar's left is +X on the wire (glTF, VRM) and −X in Unity (what UniVRM does on import).
    // A rotation R becomes S·R·S (devices), S·R·M (a joint's world rotation) or M·R·M (a joint's
    // rotation relative to its parent); each is a proper rotation, written below as a quaternion.
    // Every function here is its own inverse except JointWorldRotation (and so LocalRotation of
    // the hips), whose inverse is JointWorldRotationFromUnity. Godot uses the wire's conventions
    // (right-handed, −Z forward, humanoids facing +Z) and needs none of this.
    public static class UnityConventions
    {
        // A world position (devices, joints, root, COM/COP): z negated. Its own inverse.
        public static Vec3 Position(Vec3 p) => new Vec3(p.X, p.Y, -p.Z);

        // A device's orientation (HMD, controllers), either way: S·R·S = (−x, −y, z, w).
        public static Quat DeviceRotation(Quat q) => new Quat(-q.X, -q.Y, q.Z, q.W);

        public static DevicePose Device(DevicePose d) => new DevicePose(Position(d.PositionWs), DeviceRotation(d.OrientationWs));

        // A joint's world rotation, wire → Unity: S·R·M = (S·R·S)·Ry(180°) = (−z, w, −x, y). Set
        // it as Transform.rotation of a bone whose rest (T-pose facing +Z) world rotation is
        // identity, e.g. UniVRM's normalized bones; for other rigs multiply by the bone's rest.
        public static Quat JointWorldRotation(Quat q) => new Quat(-q.Z, q.W, -q.X, q.Y);

        // Unity → wire, the inverse of JointWorldRotation (R = S·R_unity·M): x = −u.z, y = u.w,
        // z = −u.x, w = u.y.
        public static Quat JointWorldRotationFromUnity(Quat u) => new Quat(-u.Z, u.W, -u.X, u.Y);

        // A joint's rotation relative to its parent (Transform.localRotation), wire → Unity and
        // back: M·R·M = (x, −y, −z, w). Not for the hips (joint 0), whose parent is the world: use
        // JointWorldRotation for it, or LocalRotation(0, q), which picks.
        public static Quat ChildLocalRotation(Quat q) => new Quat(q.X, -q.Y, -q.Z, q.W);

        // The frame's rotation of joint `index` as a Unity localRotation (hips: world).
        public static Quat LocalRotation(int index, Quat q) => index == 0 ? JointWorldRotation(q) : ChildLocalRotation(q);

        // A vector in an avatar's model or bone frame (rest offsets, eyes): x negated (M).
        public static Vec3 ModelVector(Vec3 v) => new Vec3(-v.X, v.Y, v.Z);

        // Every joint of a composed body (BodyComposer.ComposeWorld) in Unity's world space.
        public static void World(JointTransform[] wireWorld, JointTransform[] unityOut)
        {
            for (int i = 0; i < Wire.JointCount; ++i)
                unityOut[i] = new JointTransform(Position(wireWorld[i].Position), JointWorldRotation(wireWorld[i].Rotation));
        }
    }
}
