using System;

namespace Embody.Client
{
    // Little-endian writer over a caller's buffer, with the frame's LSB-first bit packing. The
    // caller sizes the buffer (BinaryCodec measures first), so writes are not bounds-checked here
    // beyond the array's own checks.
    internal struct ByteWriter
    {
        private readonly byte[] buffer_;
        private int pos_;
        private ulong bits_;
        private int bitCount_;

        public ByteWriter(byte[] buffer)
        {
            buffer_ = buffer;
            pos_ = 0;
            bits_ = 0;
            bitCount_ = 0;
        }

        public void U8(byte v) => buffer_[pos_++] = v;

        public void U16(ushort v)
        {
            U8((byte)v);
            U8((byte)(v >> 8));
        }

        public void I16(short v) => U16((ushort)v);

        public void U32(uint v)
        {
            for (int i = 0; i < 4; ++i)
                U8((byte)(v >> (8 * i)));
        }

        public void U64(ulong v)
        {
            for (int i = 0; i < 8; ++i)
                U8((byte)(v >> (8 * i)));
        }

        public void F32(float v) => U32((uint)BitConverter.SingleToInt32Bits(v));
        public void F64(double v) => U64((ulong)BitConverter.DoubleToInt64Bits(v));

        // Position in int16 millimetres: floor(v · 1000 + 0.5) in double (range checked before).
        public void Vec3Mm(Vec3 p)
        {
            I16((short)Math.Floor(p.X * 1000.0 + 0.5));
            I16((short)Math.Floor(p.Y * 1000.0 + 0.5));
            I16((short)Math.Floor(p.Z * 1000.0 + 0.5));
        }

        // The low `count` bits of v, lowest first: bit k of the block is bit k mod 8 of byte k div 8.
        public void Bits(uint v, int count)
        {
            bits_ |= (ulong)(v & ((1u << count) - 1u)) << bitCount_;
            bitCount_ += count;
            while (bitCount_ >= 8)
            {
                U8((byte)bits_);
                bits_ >>= 8;
                bitCount_ -= 8;
            }
        }

        // Pads the bit block with zero bits to the next byte.
        public void Align()
        {
            if (bitCount_ > 0)
                U8((byte)bits_);
            bits_ = 0;
            bitCount_ = 0;
        }
    }

    // Little-endian reader. The caller checks Remaining before each group of reads.
    internal struct ByteReader
    {
        private readonly byte[] data_;
        private readonly int end_;
        private int pos_;
        private ulong bits_;
        private int bitCount_;

        public ByteReader(byte[] data, int count, int start)
        {
            data_ = data;
            end_ = count;
            pos_ = start;
            bits_ = 0;
            bitCount_ = 0;
        }

        public int Remaining => end_ - pos_;

        public byte U8() => data_[pos_++];
        public ushort U16() => (ushort)(U8() | (U8() << 8));
        public short I16() => (short)U16();

        public uint U32()
        {
            uint v = 0;
            for (int i = 0; i < 4; ++i)
                v |= (uint)U8() << (8 * i);
            return v;
        }

        public ulong U64()
        {
            ulong v = 0;
            for (int i = 0; i < 8; ++i)
                v |= (ulong)U8() << (8 * i);
            return v;
        }

        public float F32() => BitConverter.Int32BitsToSingle((int)U32());
        public double F64() => BitConverter.Int64BitsToDouble((long)U64());

        public uint Bits(int count)
        {
            while (bitCount_ < count)
            {
                bits_ |= (ulong)U8() << bitCount_;
                bitCount_ += 8;
            }
            uint v = (uint)(bits_ & ((1ul << count) - 1ul));
            bits_ >>= count;
            bitCount_ -= count;
            return v;
        }

        // Drops the padding bits of the current byte.
        public void Align()
        {
            bits_ = 0;
            bitCount_ = 0;
        }
    }
}
