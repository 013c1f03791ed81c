using System;
using NUnit.Framework;

namespace Embody.Client.Tests
{
    // The wire → Unity mapping of docs/conventions.md ("Unity"), checked on known poses and by its
    // defining property: a Unity rotation applied to a Unity vector gives the Unity image of the
    // wire rotation applied to the wire vector.
    [TestFixture]
    public class UnityConventionsTests
    {
        private const float Eps = 1e-5f;
        private static readonly Quat FacingMinusZ = new Quat(0, 1, 0, 0);  // 180° about +Y

        private static void AreNear(Vec3 expected, Vec3 actual, float eps = Eps, string what = "")
        {
            Assert.That(Vec3.Distance(expected, actual), Is.LessThanOrEqualTo(eps), what + ": " + expected + " vs " + actual);
        }

        private static void AreSameRotation(Quat expected, Quat actual, string what = "")
        {
            Assert.That(Quat.AngleBetween(expected, actual), Is.LessThanOrEqualTo(1e-5), what + ": " + expected + " vs " + actual);
        }

        private static AvatarInfo Skeleton()
        {
            byte[] data = VectorFiles.Read("welcome_two_avatars.txt");
            return ((WelcomeMessage)TextCodec.DecodeServer(data, data.Length).Value).Avatars[0];
        }

        private static Quat Random(Random r) =>
            new Quat((float)(r.NextDouble() * 2 - 1), (float)(r.NextDouble() * 2 - 1), (float)(r.NextDouble() * 2 - 1),
                     (float)(r.NextDouble() * 2 - 1)).Normalized;

        [Test]
        public void AUserFacingMinusZOnTheWireFacesPlusZInUnityWithHipsAtIdentity()
        {
            Assert.AreEqual(Quat.Identity, UnityConventions.JointWorldRotation(FacingMinusZ));
            // And a hips rotation of identity on the wire (avatar facing wire +Z = Unity −Z) is a
            // half turn in Unity.
            AreSameRotation(new Quat(0, 1, 0, 0), UnityConventions.JointWorldRotation(Quat.Identity));
        }

        [Test]
        public void TheAvatarsLeftHandIsOnUnitysMinusXSideWhenItFacesPlusZ()
        {
            AvatarInfo avatar = Skeleton();
            var state = new AvatarState { AvatarId = avatar.Id, RootPositionWs = new Vec3(0.5f, 0.94f, -2f) };
            state.RotationsLs[0] = FacingMinusZ;
            var wire = new JointTransform[Wire.JointCount];
            var unity = new JointTransform[Wire.JointCount];
            BodyComposer.ComposeWorld(avatar, state, wire);
            UnityConventions.World(wire, unity);
            int hips = HumanoidBones.IndexOfVrm("hips"), left = HumanoidBones.IndexOfVrm("leftHand"),
                right = HumanoidBones.IndexOfVrm("rightHand"), head = HumanoidBones.IndexOfVrm("head"),
                toes = HumanoidBones.IndexOfVrm("leftToes");
            AreNear(new Vec3(0.5f, 0.94f, 2f), unity[hips].Position, Eps, "root: z negated");
            // T-pose arm span: shoulder + upper arm + lower arm + hand offsets along the model's +X.
            float reach = 0;
            for (int j = HumanoidBones.IndexOfVrm("leftShoulder"); j <= left; ++j)
                reach += avatar.RestOffsetsLs[j].X;
            Assert.That(unity[left].Position.X, Is.EqualTo(0.5f - reach).Within(Eps), "left hand on −X");
            Assert.That(unity[right].Position.X, Is.EqualTo(0.5f + reach).Within(Eps), "right hand on +X");
            Assert.That(unity[head].Position.Y, Is.GreaterThan(unity[hips].Position.Y + 0.4f), "head above hips");
            Assert.That(unity[toes].Position.Z, Is.GreaterThan(unity[hips].Position.Z), "toes point to Unity +Z");
            foreach (JointTransform t in unity)
                AreSameRotation(Quat.Identity, t.Rotation, "every joint at its Unity rest");
        }

        [Test]
        public void UnityRotationsActOnUnityVectorsAsWireRotationsOnWireVectors()
        {
            var r = new Random(22);
            var vectors = new[] { new Vec3(1, 0, 0), new Vec3(0, 1, 0), new Vec3(0, 0, 1), new Vec3(0.3f, -0.5f, 0.8f) };
            for (int n = 0; n < 200; ++n)
            {
                Quat q = Random(r);
                foreach (Vec3 v in vectors)
                {
                    // Joints: model vectors map by M, world vectors by S.
                    AreNear(UnityConventions.Position(q.Rotate(v)),
                            UnityConventions.JointWorldRotation(q).Rotate(UnityConventions.ModelVector(v)), Eps, "joint world");
                    // Devices: both sides map by S.
                    AreNear(UnityConventions.Position(q.Rotate(v)),
                            UnityConventions.DeviceRotation(q).Rotate(UnityConventions.Position(v)), Eps, "device");
                    // Local rotations act in model space on both sides: M.
                    AreNear(UnityConventions.ModelVector(q.Rotate(v)),
                            UnityConventions.ChildLocalRotation(q).Rotate(UnityConventions.ModelVector(v)), Eps, "local");
                }
                AreSameRotation(q, UnityConventions.JointWorldRotationFromUnity(UnityConventions.JointWorldRotation(q)), "inverse");
            }
        }

        [Test]
        public void UnityForwardKinematicsOfConvertedLocalRotationsGivesTheConvertedBody()
        {
            // What a Unity rig does with Transform.localRotation and its own (mirrored) rest offsets
            // must land every joint where the wire's body is, mapped by S.
            AvatarInfo avatar = Skeleton();
            var r = new Random(7);
            var state = new AvatarState { RootPositionWs = new Vec3(-1f, 0.9f, 3f) };
            for (int j = 0; j < Wire.JointCount; ++j)
                state.RotationsLs[j] = Random(r);
            var wire = new JointTransform[Wire.JointCount];
            BodyComposer.ComposeWorld(avatar, state, wire);
            var unity = new JointTransform[Wire.JointCount];
            unity[0] = new JointTransform(UnityConventions.Position(state.RootPositionWs),
                                          UnityConventions.LocalRotation(0, state.RotationsLs[0]));
            for (int j = 1; j < Wire.JointCount; ++j)
            {
                JointTransform p = unity[Wire.JointParents[j]];
                unity[j] = new JointTransform(p.Position + p.Rotation.Rotate(UnityConventions.ModelVector(avatar.RestOffsetsLs[j])),
                                              p.Rotation * UnityConventions.LocalRotation(j, state.RotationsLs[j]));
            }
            for (int j = 0; j < Wire.JointCount; ++j)
            {
                AreNear(UnityConventions.Position(wire[j].Position), unity[j].Position, 1e-5f, Wire.JointNames[j]);
                AreSameRotation(UnityConventions.JointWorldRotation(wire[j].Rotation), unity[j].Rotation, Wire.JointNames[j]);
            }
        }

        [Test]
        public void AnHmdTurnedRightInUnityLooksDownWirePlusXToo()
        {
            // Unity's Quaternion.Euler(0, 90, 0): the camera's +Z turns to +X.
            var unityYaw = new Quat(0, (float)Math.Sqrt(0.5), 0, (float)Math.Sqrt(0.5));
            AreNear(new Vec3(1, 0, 0), unityYaw.Rotate(new Vec3(0, 0, 1)), Eps, "Unity");
            Quat wire = UnityConventions.DeviceRotation(unityYaw);
            AreNear(new Vec3(1, 0, 0), wire.Rotate(new Vec3(0, 0, -1)), Eps, "wire (OpenXR views look down −Z)");
            Assert.AreEqual(Quat.Identity, UnityConventions.DeviceRotation(Quat.Identity));
        }

        [Test]
        public void PascalNamesAreUnityHumanBodyBonesNames()
        {
            Assert.AreEqual("Hips", HumanoidBones.PascalNames[0]);
            Assert.AreEqual("UpperChest", HumanoidBones.PascalNames[3]);
            Assert.AreEqual("LeftLowerArm", HumanoidBones.PascalNames[8]);
            Assert.AreEqual("RightToes", HumanoidBones.PascalNames[21]);
            Assert.AreEqual(13, HumanoidBones.IndexOfVrm("rightHand"));
            Assert.AreEqual(-1, HumanoidBones.IndexOfVrm("leftThumbProximal"));
        }
    }
}
