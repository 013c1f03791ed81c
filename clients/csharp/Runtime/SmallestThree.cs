using System;

namespace Embody.Client
{
    // The frame's 29-bit rotation code, "smallest three" (docs/protocol.md §5, Gaffer On Games):
    // bits 27–28 the index of the dropped (largest) component, then the other three as 9-bit codes
    // c ∈ [0, 510], c = floor(s · q_j · 255 / (1/√2) + 0.5) + 255. All arithmetic in IEEE double,
    // in the order written there, so every language produces the same bytes.
    public static class SmallestThree
    {
        private const double SqrtHalf = 0.70710678118654752440;
        private const double CodeCenter = Wire.RotationCodeCenter;
        private const uint ComponentMask = (1u << Wire.RotationComponentBits) - 1u;

        // q need not be unit (it is normalised first) but must be finite and non-zero.
        public static uint Quantize(Quat q)
        {
            double[] c = { q.X, q.Y, q.Z, q.W };
            double norm = Math.Sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]);
            int largest = 0;
            for (int i = 0; i < 4; ++i)
            {
                c[i] = c[i] / norm;
                if (Math.Abs(c[i]) > Math.Abs(c[largest]))
                    largest = i;
            }
            double sign = c[largest] < 0 ? -1.0 : 1.0;
            uint code = (uint)largest << (3 * Wire.RotationComponentBits);
            int shift = 2 * Wire.RotationComponentBits;
            for (int i = 0; i < 4; ++i)
            {
                if (i == largest)
                    continue;
                double scaled = sign * c[i] * CodeCenter / SqrtHalf;
                double v = Math.Floor(scaled + 0.5) + CodeCenter;
                v = Math.Max(0.0, Math.Min(Wire.RotationCodeMax, v));
                code |= (uint)v << shift;
                shift -= Wire.RotationComponentBits;
            }
            return code;
        }

        // Code 511 in a component is OutOfRange; kept components whose squares sum above 1 are
        // NonUnitQuaternion.
        public static DecodeError Dequantize(uint code, out Quat q)
        {
            int largest = (int)((code >> (3 * Wire.RotationComponentBits)) &
                                ((1u << Wire.RotationIndexBits) - 1u));
            double[] c = { 0, 0, 0, 0 };
            int shift = 2 * Wire.RotationComponentBits;
            double sum = 0;
            q = Quat.Identity;
            for (int i = 0; i < 4; ++i)
            {
                if (i == largest)
                    continue;
                uint v = (code >> shift) & ComponentMask;
                shift -= Wire.RotationComponentBits;
                if (v > Wire.RotationCodeMax)
                    return DecodeError.OutOfRange;
                c[i] = (v - CodeCenter) * SqrtHalf / CodeCenter;
                sum = sum + c[i] * c[i];
            }
            if (sum > 1.0)
                return DecodeError.NonUnitQuaternion;
            c[largest] = Math.Sqrt(1.0 - sum);
            q = new Quat((float)c[0], (float)c[1], (float)c[2], (float)c[3]);
            return DecodeError.None;
        }
    }
}
