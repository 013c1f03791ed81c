using System.Collections.Generic;

namespace Embody.Client
{
    // The messages of the Embody protocol, version 1 (docs/protocol.md), as plain classes. Positions
    // and rotations are in the wire's space (right-handed, +Y up, −Z forward, metres; quaternions
    // x y z w) until UnityConventions converts them. Codecs: BinaryCodec and TextCodec.

    // ---- Client → server -------------------------------------------------------------------

    public abstract class ClientMessage
    {
        // The JSON "type" of this message.
        public abstract string Type { get; }
    }

    public struct DevicePose
    {
        public Vec3 PositionWs;
        // Unit; identity looks down −Z (OpenXR, WebXR).
        public Quat OrientationWs;

        public DevicePose(Vec3 positionWs, Quat orientationWs)
        {
            PositionWs = positionWs;
            OrientationWs = orientationWs;
        }
    }

    // One sample of the three tracked devices: binary (type 1) or JSON ("type":"pose").
    public sealed class PoseMessage : ClientMessage
    {
        public override string Type => "pose";
        // The client's counter, +1 per pose; the server echoes it as LastSeq in frames.
        public uint Seq;
        // The client's clock, seconds, finite and ≥ 0 (for latency measurement only).
        public double ClientTimeS;
        // Bit i set: device i (Device) is tracked. Bits 3–7 are zero.
        public byte ValidMask;
        // Indexed by Device. A device whose bit is clear decodes as zero position and identity.
        public readonly DevicePose[] Devices = NewDevices();

        public bool IsValid(Device d) => ((ValidMask >> (int)d) & 1) != 0;

        public void Set(Device d, DevicePose pose)
        {
            Devices[(int)d] = pose;
            ValidMask |= (byte)(1 << (int)d);
        }

        internal static DevicePose[] NewDevices()
        {
            var devices = new DevicePose[Wire.DeviceCount];
            for (int i = 0; i < devices.Length; ++i)
                devices[i].OrientationWs = Quat.Identity;
            return devices;
        }
    }

    public sealed class BodyProfile
    {
        public Sex Sex = Sex.Female;
        // [Wire.MinMassKg, Wire.MaxMassKg].
        public float MassKg = 70f;
        // [Wire.MinHeightM, Wire.MaxHeightM]; null: the server measures it from the HMD.
        public float? HeightM;
    }

    // The first message on a connection.
    public sealed class JoinMessage : ClientMessage
    {
        public override string Type => "join";
        // Must be Wire.ProtocolVersion (the decoder refuses others with BadVersion).
        public uint Version = Wire.ProtocolVersion;
        // Identifier: 1–64 of [A-Za-z0-9_-].
        public string Room = "";
        // Display name: 1–64 UTF-8 bytes.
        public string Name = "";
        // Join token (JoinToken), when it is not in the URL's ?token=.
        public string Token;
        public BodyProfile Profile = new BodyProfile();
        // The avatar model others should draw (a URL or a model's name), display only: 1 to
        // Wire.MaxAvatarBytes UTF-8 bytes without control characters; null for none.
        public string Avatar;
    }

    // Re-measure: every field given replaces the profile's; without HeightM the server takes the
    // height from the current HMD pose.
    public sealed class CalibrateMessage : ClientMessage
    {
        public override string Type => "calibrate";
        public Sex? Sex;
        public float? MassKg;
        public float? HeightM;
        // The proportions of the humanoid the user wears (e.g. measured from their model); null
        // keeps the server's default humanoid (or the proportions sent before).
        public Proportions Proportions;
    }

    // A humanoid's proportions, each a fraction of its stature (docs/protocol.md §3, "The avatar's
    // proportions"): every field in [0, 1]; ankle height, widths and lengths > 0; heights in the
    // order ankle < knee < hip < shoulder <= neck < chin < eye; the trunk shares sum below 1.
    public sealed class Proportions
    {
        public float EyeHeight, ChinHeight, NeckHeight, ShoulderHeight, HipHeight, KneeHeight, AnkleHeight;
        public float ShoulderWidth, HipWidth, UpperArmLength, ForearmLength, HandLength, FootLength;
        public float EyeForward, UpperTrunkShare, MiddleTrunkShare;

        // JSON keys in canonical order, with the field each names.
        public static readonly string[] Keys =
        {
            "eye_height", "chin_height", "neck_height", "shoulder_height", "hip_height", "knee_height",
            "ankle_height", "shoulder_width", "hip_width", "upper_arm_length", "forearm_length",
            "hand_length", "foot_length", "eye_forward", "upper_trunk_share", "middle_trunk_share",
        };

        public float Get(int i)
        {
            switch (i)
            {
                case 0: return EyeHeight; case 1: return ChinHeight; case 2: return NeckHeight;
                case 3: return ShoulderHeight; case 4: return HipHeight; case 5: return KneeHeight;
                case 6: return AnkleHeight; case 7: return ShoulderWidth; case 8: return HipWidth;
                case 9: return UpperArmLength; case 10: return ForearmLength; case 11: return HandLength;
                case 12: return FootLength; case 13: return EyeForward; case 14: return UpperTrunkShare;
                default: return MiddleTrunkShare;
            }
        }

        public void Set(int i, float v)
        {
            switch (i)
            {
                case 0: EyeHeight = v; break; case 1: ChinHeight = v; break; case 2: NeckHeight = v; break;
                case 3: ShoulderHeight = v; break; case 4: HipHeight = v; break; case 5: KneeHeight = v; break;
                case 6: AnkleHeight = v; break; case 7: ShoulderWidth = v; break; case 8: HipWidth = v; break;
                case 9: UpperArmLength = v; break; case 10: ForearmLength = v; break; case 11: HandLength = v; break;
                case 12: FootLength = v; break; case 13: EyeForward = v; break; case 14: UpperTrunkShare = v; break;
                default: MiddleTrunkShare = v; break;
            }
        }

        public bool IsValid()
        {
            for (int i = 0; i < Keys.Length; ++i)
            {
                float v = Get(i);
                if (float.IsNaN(v) || float.IsInfinity(v) || v < 0f || v > 1f)
                    return false;
            }
            bool positive = AnkleHeight > 0f && ShoulderWidth > 0f && HipWidth > 0f && UpperArmLength > 0f
                            && ForearmLength > 0f && HandLength > 0f && FootLength > 0f;
            bool ordered = AnkleHeight < KneeHeight && KneeHeight < HipHeight && HipHeight < ShoulderHeight
                           && ShoulderHeight <= NeckHeight && NeckHeight < ChinHeight && ChinHeight < EyeHeight;
            return positive && ordered && UpperTrunkShare + MiddleTrunkShare < 1f;
        }
    }

    public sealed class LeaveMessage : ClientMessage
    {
        public override string Type => "leave";
    }

    public sealed class PingMessage : ClientMessage
    {
        public override string Type => "ping";
        public double ClientTimeS;
    }

    // ---- Server → client -------------------------------------------------------------------

    public abstract class ServerMessage
    {
        public abstract string Type { get; }
    }

    public sealed class AvatarInfo
    {
        // Server-assigned, 1–65535, unique in the room.
        public ushort Id;
        public string Name = "";
        public BodyProfile Profile = new BodyProfile();
        // Rest offset of each joint in its parent's space, metres, scaled to this user (wire
        // space, rest pose a T-pose facing +Z). Joint 0's is from the model origin on the floor.
        public readonly Vec3[] RestOffsetsLs = new Vec3[Wire.JointCount];
        // The point between the eyes relative to the head joint, in the head joint's frame
        // (+Y up, +Z forward), metres; null until the server has calibrated the avatar.
        public Vec3? Eyes;
        // The avatar model its join named (JoinMessage.Avatar), relayed; null for none.
        public string Avatar;
    }

    public sealed class WelcomeMessage : ServerMessage
    {
        public override string Type => "welcome";
        // Yours.
        public ushort AvatarId;
        public string Room = "";
        // [Wire.MinTickRateHz, Wire.MaxTickRateHz].
        public uint TickRateHz = 60;
        // The server clock, seconds (frames' ServerTimeS use the same clock).
        public double ServerTimeS;
        // Everyone in the room, you included; at most Wire.MaxAvatarsPerFrame.
        public readonly List<AvatarInfo> Avatars = new List<AvatarInfo>();
    }

    public sealed class AvatarJoinedMessage : ServerMessage
    {
        public override string Type => "avatar_joined";
        public AvatarInfo Avatar = new AvatarInfo();
    }

    // Sent after a calibrate changed someone's profile or skeleton (and once the server has
    // calibrated a new avatar, with its Eyes).
    public sealed class AvatarUpdatedMessage : ServerMessage
    {
        public override string Type => "avatar_updated";
        public AvatarInfo Avatar = new AvatarInfo();
    }

    public sealed class AvatarLeftMessage : ServerMessage
    {
        public override string Type => "avatar_left";
        public ushort Id;
    }

    public sealed class ErrorMessage : ServerMessage
    {
        public override string Type => "error";
        public ErrorCode Code = ErrorCode.BadMessage;
        // For humans (at most Wire.MaxErrorMessageBytes); do not parse.
        public string Message = "";
    }

    public sealed class PongMessage : ServerMessage
    {
        public override string Type => "pong";
        // Echoed from the ping.
        public double ClientTimeS;
        public double ServerTimeS;
    }

    // ---- The binary frame (server → client, type 2) ----------------------------------------

    // One avatar's solved body.
    public sealed class AvatarState
    {
        public ushort AvatarId;
        // The seq of the latest pose applied to this avatar (0 before the first).
        public uint LastSeq;
        // Hips position, world space, quantised to 1 mm.
        public Vec3 RootPositionWs;
        // LOCAL rotations: joint i relative to its parent (Wire.JointParents); joint 0 relative to
        // world space, including the 180° yaw of docs/conventions.md.
        public readonly Quat[] RotationsLs = NewRotations();
        // [left, right].
        public readonly FootState[] Feet = new FootState[2];
        // Step progress t in [0, 1] of [left, right], quantised to 1/255; null when absent.
        public float[] StepProgress;
        // Centre of mass and of pressure, world space, 1 mm; present together or not at all.
        public Vec3? ComWs;
        public Vec3? CopWs;

        internal static Quat[] NewRotations()
        {
            var r = new Quat[Wire.JointCount];
            for (int i = 0; i < r.Length; ++i)
                r[i] = Quat.Identity;
            return r;
        }
    }

    public sealed class Frame
    {
        public uint Tick;
        // The server clock, seconds (the clock of WelcomeMessage.ServerTimeS).
        public double ServerTimeS;
        public readonly List<AvatarState> Avatars = new List<AvatarState>();

        public AvatarState Find(ushort avatarId)
        {
            foreach (var a in Avatars)
                if (a.AvatarId == avatarId)
                    return a;
            return null;
        }
    }
}
