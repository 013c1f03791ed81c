using System;

namespace Embody.Client
{
    // The binary messages (docs/protocol.md §4–5), little-endian: the client → server pose (type
    // 1, 100 bytes) and the server → client frame (type 2). Decoders check in the same order as
    // the C++ codec (proto/src/binary.cpp), so every language names the same error for the same
    // bytes; they never throw on input. Encoders return an EncodeError instead of throwing.
    public static class BinaryCodec
    {
        private const int FootMask = (1 << Wire.FrameFootStateBits) - 1;

        // The type byte of a binary message, after checking its length and version.
        public static DecodeError PeekType(byte[] data, int count, out BinaryType type)
        {
            type = 0;
            if (count < 2)
                return DecodeError.Truncated;
            if (data[0] != Wire.ProtocolVersion)
                return DecodeError.BadVersion;
            if (data[1] != (byte)BinaryType.Pose && data[1] != (byte)BinaryType.Frame)
                return DecodeError.UnknownType;
            type = (BinaryType)data[1];
            return DecodeError.None;
        }

        // ---- Pose -----------------------------------------------------------------------------

        // Writes pose into buffer[0..Wire.PoseBinaryBytes). A device whose bit is clear is written
        // as zero position and identity orientation. No allocation (the client's send loop calls
        // it per pose).
        public static EncodeError EncodePose(PoseMessage pose, byte[] buffer)
        {
            if (buffer.Length < Wire.PoseBinaryBytes)
                return EncodeError.BufferTooSmall;
            if ((pose.ValidMask & ~Wire.PoseValidMaskBits) != 0 || double.IsNaN(pose.ClientTimeS) ||
                double.IsInfinity(pose.ClientTimeS) || pose.ClientTimeS < 0)
                return EncodeError.InvalidValue;
            for (int i = 0; i < Wire.DeviceCount; ++i)
            {
                if (pose.IsValid((Device)i) && (CheckPosition(pose.Devices[i].PositionWs) != DecodeError.None ||
                                                CheckUnit(pose.Devices[i].OrientationWs) != DecodeError.None))
                    return EncodeError.InvalidValue;
            }
            var w = new ByteWriter(buffer);
            w.U8(Wire.ProtocolVersion);
            w.U8((byte)BinaryType.Pose);
            w.U8(pose.ValidMask);
            w.U8(0);
            w.U32(pose.Seq);
            w.F64(pose.ClientTimeS);
            for (int i = 0; i < Wire.DeviceCount; ++i)
            {
                bool valid = pose.IsValid((Device)i);
                Vec3 p = valid ? pose.Devices[i].PositionWs : Vec3.Zero;
                Quat q = valid ? pose.Devices[i].OrientationWs : Quat.Identity;
                w.F32(p.X);
                w.F32(p.Y);
                w.F32(p.Z);
                w.F32(q.X);
                w.F32(q.Y);
                w.F32(q.Z);
                w.F32(q.W);
            }
            return EncodeError.None;
        }

        public static Decoded<PoseMessage> DecodePose(byte[] data, int count)
        {
            if (count > Wire.MaxClientMessageBytes)
                return Decoded<PoseMessage>.Fail(DecodeError.Oversized);
            BinaryType type;
            DecodeError e = PeekType(data, count, out type);
            if (e != DecodeError.None)
                return Decoded<PoseMessage>.Fail(e);
            if (type != BinaryType.Pose)
                return Decoded<PoseMessage>.Fail(DecodeError.UnexpectedType);
            if (count < Wire.PoseBinaryBytes)
                return Decoded<PoseMessage>.Fail(DecodeError.Truncated);
            if (count > Wire.PoseBinaryBytes)
                return Decoded<PoseMessage>.Fail(DecodeError.TrailingBytes);
            var r = new ByteReader(data, count, 2);
            var pose = new PoseMessage();
            byte mask = r.U8();
            byte reserved = r.U8();
            pose.Seq = r.U32();
            pose.ClientTimeS = r.F64();
            if (reserved != 0 || (mask & ~Wire.PoseValidMaskBits) != 0)
                return Decoded<PoseMessage>.Fail(DecodeError.OutOfRange);
            if (double.IsNaN(pose.ClientTimeS) || double.IsInfinity(pose.ClientTimeS))
                return Decoded<PoseMessage>.Fail(DecodeError.NotFinite);
            if (pose.ClientTimeS < 0)
                return Decoded<PoseMessage>.Fail(DecodeError.OutOfRange);
            for (int i = 0; i < Wire.DeviceCount; ++i)
            {
                var p = new Vec3(r.F32(), r.F32(), r.F32());
                var q = new Quat(r.F32(), r.F32(), r.F32(), r.F32());
                if (((mask >> i) & 1) == 0)
                    continue;  // an invalid device's bytes are ignored, not validated
                if ((e = CheckPosition(p)) != DecodeError.None || (e = CheckUnit(q)) != DecodeError.None)
                    return Decoded<PoseMessage>.Fail(e);
                pose.Set((Device)i, new DevicePose(p, q));
            }
            return Decoded<PoseMessage>.Success(pose);
        }

        // ---- Frame ----------------------------------------------------------------------------

        // Bytes one avatar takes in a frame (93, 95, 105 or 107).
        public static int MeasureAvatar(AvatarState a) =>
            Wire.AvatarBaseBytes + (a.StepProgress != null ? Wire.AvatarStepProgressBytes : 0) +
            (a.ComWs.HasValue ? Wire.AvatarDebugBytes : 0);

        // The frame's bytes, or null with the reason (servers encode frames; this serves tests,
        // tools and stand-in servers).
        public static byte[] EncodeFrame(Frame frame, out EncodeError error)
        {
            error = EncodeError.None;
            if (frame.Avatars.Count > Wire.MaxAvatarsPerFrame)
            {
                error = EncodeError.TooManyAvatars;
                return null;
            }
            int size = Wire.FrameHeaderBytes;
            foreach (var a in frame.Avatars)
                size += MeasureAvatar(a);
            var buffer = new byte[size];
            var w = new ByteWriter(buffer);
            w.U8(Wire.ProtocolVersion);
            w.U8((byte)BinaryType.Frame);
            w.U16((ushort)frame.Avatars.Count);
            w.U32(frame.Tick);
            w.F64(frame.ServerTimeS);
            foreach (var a in frame.Avatars)
            {
                error = EncodeAvatar(a, ref w);
                if (error != EncodeError.None)
                    return null;
            }
            return buffer;
        }

        private static EncodeError EncodeAvatar(AvatarState a, ref ByteWriter w)
        {
            bool debug = a.ComWs.HasValue;
            if (CheckPosition(a.RootPositionWs) != DecodeError.None || debug != a.CopWs.HasValue ||
                (debug && (CheckPosition(a.ComWs.Value) != DecodeError.None ||
                           CheckPosition(a.CopWs.Value) != DecodeError.None)))
                return EncodeError.InvalidValue;
            int left = (int)a.Feet[0], right = (int)a.Feet[1];
            if (left > 2 || right > 2 || (a.StepProgress != null && a.StepProgress.Length != 2))
                return EncodeError.InvalidValue;
            var codes = new uint[Wire.JointCount];
            for (int j = 0; j < Wire.JointCount; ++j)
            {
                Quat q = a.RotationsLs[j];
                if (!q.IsFinite || (q.X == 0 && q.Y == 0 && q.Z == 0 && q.W == 0))
                    return EncodeError.InvalidValue;
                codes[j] = SmallestThree.Quantize(q);
            }
            int flags = left | (right << Wire.FrameFootStateBits);
            if (a.StepProgress != null)
                flags |= Wire.FrameFlagStepProgress;
            if (debug)
                flags |= Wire.FrameFlagDebug;
            w.U16(a.AvatarId);
            w.U32(a.LastSeq);
            w.U8((byte)flags);
            w.Vec3Mm(a.RootPositionWs);
            foreach (uint code in codes)
                w.Bits(code, Wire.RotationBits);
            w.Align();
            if (a.StepProgress != null)
            {
                foreach (float p in a.StepProgress)
                {
                    if (float.IsNaN(p) || float.IsInfinity(p))
                        return EncodeError.InvalidValue;
                    double c = p < 0 ? 0.0 : (p > 1 ? 1.0 : p);
                    w.U8((byte)Math.Floor(c * Wire.StepProgressCodeMax + 0.5));
                }
            }
            if (debug)
            {
                w.Vec3Mm(a.ComWs.Value);
                w.Vec3Mm(a.CopWs.Value);
            }
            return EncodeError.None;
        }

        public static Decoded<Frame> DecodeFrame(byte[] data, int count)
        {
            if (count > Wire.MaxServerMessageBytes)
                return Decoded<Frame>.Fail(DecodeError.Oversized);
            BinaryType type;
            DecodeError e = PeekType(data, count, out type);
            if (e != DecodeError.None)
                return Decoded<Frame>.Fail(e);
            if (type != BinaryType.Frame)
                return Decoded<Frame>.Fail(DecodeError.UnexpectedType);
            if (count < Wire.FrameHeaderBytes)
                return Decoded<Frame>.Fail(DecodeError.Truncated);
            var r = new ByteReader(data, count, 2);
            int avatars = r.U16();
            var frame = new Frame { Tick = r.U32(), ServerTimeS = r.F64() };
            if (double.IsNaN(frame.ServerTimeS) || double.IsInfinity(frame.ServerTimeS))
                return Decoded<Frame>.Fail(DecodeError.NotFinite);
            if (frame.ServerTimeS < 0 || avatars > Wire.MaxAvatarsPerFrame)
                return Decoded<Frame>.Fail(DecodeError.OutOfRange);
            // Each avatar needs at least the base bytes: refuse a count the bytes cannot hold
            // before allocating for it.
            if (r.Remaining < avatars * Wire.AvatarBaseBytes)
                return Decoded<Frame>.Fail(DecodeError.Truncated);
            for (int i = 0; i < avatars; ++i)
            {
                AvatarState a;
                if ((e = DecodeAvatar(ref r, out a)) != DecodeError.None)
                    return Decoded<Frame>.Fail(e);
                frame.Avatars.Add(a);
            }
            if (r.Remaining != 0)
                return Decoded<Frame>.Fail(DecodeError.TrailingBytes);
            return Decoded<Frame>.Success(frame);
        }

        private static DecodeError DecodeAvatar(ref ByteReader r, out AvatarState a)
        {
            a = null;
            if (r.Remaining < Wire.AvatarBaseBytes)
                return DecodeError.Truncated;
            ushort id = r.U16();
            uint lastSeq = r.U32();
            int flags = r.U8();
            short[] root = { r.I16(), r.I16(), r.I16() };
            var codes = new uint[Wire.JointCount];
            for (int j = 0; j < Wire.JointCount; ++j)
                codes[j] = r.Bits(Wire.RotationBits);
            r.Align();
            int extra = ((flags & Wire.FrameFlagStepProgress) != 0 ? Wire.AvatarStepProgressBytes : 0) +
                        ((flags & Wire.FrameFlagDebug) != 0 ? Wire.AvatarDebugBytes : 0);
            if (r.Remaining < extra)
                return DecodeError.Truncated;
            byte[] progress = null;
            if ((flags & Wire.FrameFlagStepProgress) != 0)
                progress = new[] { r.U8(), r.U8() };
            short[] debugMm = null;
            if ((flags & Wire.FrameFlagDebug) != 0)
            {
                debugMm = new short[6];
                for (int i = 0; i < 6; ++i)
                    debugMm[i] = r.I16();
            }

            int left = flags & FootMask, right = (flags >> Wire.FrameFootStateBits) & FootMask;
            if (id == 0 || (flags & Wire.FrameFlagReserved) != 0 || left > 2 || right > 2)
                return DecodeError.OutOfRange;
            if (!MmInRange(root, 0, 3))
                return DecodeError.OutOfRange;
            var state = new AvatarState { AvatarId = id, LastSeq = lastSeq };
            state.Feet[0] = (FootState)left;
            state.Feet[1] = (FootState)right;
            state.RootPositionWs = FromMm(root, 0);
            for (int j = 0; j < Wire.JointCount; ++j)
            {
                DecodeError e = SmallestThree.Dequantize(codes[j], out state.RotationsLs[j]);
                if (e != DecodeError.None)
                    return e;
            }
            if (progress != null)
                state.StepProgress = new[] { (float)(progress[0] / (double)Wire.StepProgressCodeMax),
                                             (float)(progress[1] / (double)Wire.StepProgressCodeMax) };
            if (debugMm != null)
            {
                if (!MmInRange(debugMm, 0, 6))
                    return DecodeError.OutOfRange;
                state.ComWs = FromMm(debugMm, 0);
                state.CopWs = FromMm(debugMm, 3);
            }
            a = state;
            return DecodeError.None;
        }

        // ---- Shared checks ---------------------------------------------------------------------

        internal static DecodeError CheckPosition(Vec3 p)
        {
            if (!p.IsFinite)
                return DecodeError.NotFinite;
            if (Math.Abs(p.X) > Wire.MaxPositionAbsM || Math.Abs(p.Y) > Wire.MaxPositionAbsM ||
                Math.Abs(p.Z) > Wire.MaxPositionAbsM)
                return DecodeError.OutOfRange;
            return DecodeError.None;
        }

        // |‖q‖ − 1| within Wire.UnitQuaternionTolerance, the norm in double from the four floats.
        internal static DecodeError CheckUnit(Quat q)
        {
            if (!q.IsFinite)
                return DecodeError.NotFinite;
            return Math.Abs(q.Norm - 1.0) > Wire.UnitQuaternionTolerance ? DecodeError.NonUnitQuaternion
                                                                         : DecodeError.None;
        }

        private static bool MmInRange(short[] mm, int start, int count)
        {
            for (int i = start; i < start + count; ++i)
                if (mm[i] > Wire.MaxPositionMm || mm[i] < -Wire.MaxPositionMm)
                    return false;
            return true;
        }

        private static Vec3 FromMm(short[] mm, int start) =>
            new Vec3((float)(mm[start] / 1000.0), (float)(mm[start + 1] / 1000.0), (float)(mm[start + 2] / 1000.0));
    }
}
