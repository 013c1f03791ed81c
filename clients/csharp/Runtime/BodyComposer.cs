using System;

namespace Embody.Client
{
    // A joint's transform: position and rotation in one space (which one is the caller's to say).
    public struct JointTransform
    {
        public Vec3 Position;
        public Quat Rotation;

        public JointTransform(Vec3 position, Quat rotation)
        {
            Position = position;
            Rotation = rotation;
        }
    }

    // Forward kinematics of one avatar of a frame (docs/protocol.md §3, welcome.skeleton): joint i's
    // world transform is parent_world · T(offset_i) · R(rotation_i); the hips' is T(root) · R(rot_0)
    // (the hips' rest offset only describes the rest pose). Output in the wire's world space; see
    // UnityConventions for Unity's. No allocation: the caller owns the 22-element output.
    public static class BodyComposer
    {
        private static readonly int HeadIndex = HumanoidBones.IndexOfVrm("head");

        public static void ComposeWorld(AvatarInfo avatar, AvatarState state, JointTransform[] worldOut)
        {
            if (worldOut == null || worldOut.Length < Wire.JointCount)
                throw new ArgumentException("needs Wire.JointCount transforms", nameof(worldOut));
            worldOut[0] = new JointTransform(state.RootPositionWs, state.RotationsLs[0]);
            // Parents precede children in wire order (proto/spec/wire.json checks it).
            for (int i = 1; i < Wire.JointCount; ++i)
            {
                JointTransform parent = worldOut[Wire.JointParents[i]];
                worldOut[i] = new JointTransform(parent.Position + parent.Rotation.Rotate(avatar.RestOffsetsLs[i]),
                                                 parent.Rotation * state.RotationsLs[i]);
            }
        }

        // Where the headset sits on this body, world space: head + R_head · eyes (eyes in the head
        // joint's frame). Null until the server has sent the avatar's eyes.
        public static Vec3? EyesWorld(AvatarInfo avatar, JointTransform[] world)
        {
            if (!avatar.Eyes.HasValue)
                return null;
            JointTransform head = world[HeadIndex];
            return head.Position + head.Rotation.Rotate(avatar.Eyes.Value);
        }
    }
}
