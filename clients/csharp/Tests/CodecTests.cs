using System;
using System.Text;
using Embody.Client.Json;
using NUnit.Framework;

namespace Embody.Client.Tests
{
    // Behaviour the shared vectors do not pin down: quantisation bounds, the strict JSON reader,
    // the canonical number form and the reconnect rule.
    [TestFixture]
    public class CodecTests
    {
        [Test]
        public void SmallestThreeKeepsAxisRotationsExactAndStaysWithinTheDocumentedBound()
        {
            float h = (float)Math.Sqrt(0.5);
            foreach (Quat q in new[] { Quat.Identity, new Quat(h, 0, 0, h), new Quat(0, 1, 0, 0), new Quat(0, 0, -h, h) })
            {
                Quat back;
                Assert.AreEqual(DecodeError.None, SmallestThree.Dequantize(SmallestThree.Quantize(q), out back));
                Assert.AreEqual(0.0, Quat.AngleBetween(q, back), 1e-7, q.ToString());
            }
            var r = new Random(1);
            double worst = 0;
            for (int n = 0; n < 20000; ++n)
            {
                Quat q = new Quat((float)(r.NextDouble() * 2 - 1), (float)(r.NextDouble() * 2 - 1),
                                  (float)(r.NextDouble() * 2 - 1), (float)(r.NextDouble() * 2 - 1)).Normalized;
                Quat back;
                SmallestThree.Dequantize(SmallestThree.Quantize(q), out back);
                worst = Math.Max(worst, Quat.AngleBetween(q, back) * 180 / Math.PI);
            }
            Assert.That(worst, Is.LessThanOrEqualTo(0.551), "docs/protocol.md §5: 0.551° at most");
            Quat unused;
            Assert.AreEqual(DecodeError.OutOfRange, SmallestThree.Dequantize(511u, out unused));
        }

        private static bool Parses(string text)
        {
            JsonValue v;
            return JsonParser.TryParse(text, out v);
        }

        [Test]
        public void TheJsonReaderRefusesWhatTheProtocolRefuses()
        {
            Assert.IsTrue(Parses(" {\"a\":[1,-2.5e3,true,null,\"\\u00e9\\ud83d\\ude00\"]} "));
            Assert.IsFalse(Parses("{\"a\":1e999}"), "overflowing number");
            Assert.IsFalse(Parses("{\"a\":NaN}"));
            Assert.IsFalse(Parses("{\"a\":01}"), "leading zero");
            Assert.IsFalse(Parses("{\"a\":\"\\ud800\"}"), "lone surrogate");
            Assert.IsFalse(Parses("{\"a\":\"tab\there\"}"), "raw control character");
            Assert.IsFalse(Parses("{\"a\":1,}"), "trailing comma");
            Assert.IsFalse(Parses("{} {}"), "two values");
            Assert.IsFalse(Parses(new string('[', JsonParser.MaxDepth + 2) + new string(']', JsonParser.MaxDepth + 2)), "too deep");
            JsonValue v;
            byte[] invalidUtf8 = { (byte)'"', 0xC3, 0x28, (byte)'"' };
            Assert.IsFalse(JsonParser.TryParse(invalidUtf8, invalidUtf8.Length, out v));
            Assert.IsTrue(JsonParser.TryParse("[1, 1.0, 1e0]", out v));
            Assert.IsTrue(v.Items[0].IsIntegerLiteral);
            Assert.IsFalse(v.Items[1].IsIntegerLiteral);
            Assert.IsFalse(v.Items[2].IsIntegerLiteral);
        }

        [Test]
        public void NumbersAreWrittenAsStdToCharsWritesThem()
        {
            Assert.AreEqual("0.1", ShortestNumber.Format(0.1));
            Assert.AreEqual("0.1", ShortestNumber.Format(0.1f));
            Assert.AreEqual("0.93882346", ShortestNumber.Format(0.93882346f));
            Assert.AreEqual("100", ShortestNumber.Format(100.0));
            Assert.AreEqual("0", ShortestNumber.Format(-0.0));
            Assert.AreEqual("-1.5", ShortestNumber.Format(-1.5f));
            Assert.AreEqual("0.001", ShortestNumber.Format(0.001), "a tie goes to fixed");
            Assert.AreEqual("1e-04", ShortestNumber.Format(0.0001), "scientific when shorter");
            Assert.AreEqual("1e+21", ShortestNumber.Format(1e21));
            Assert.AreEqual("123456789012", ShortestNumber.Format(123456789012.0));
            Assert.AreEqual("1234.5625", ShortestNumber.Format(1234.5625));
            Assert.AreEqual("0.30000000000000004", ShortestNumber.Format(0.1 + 0.2));
        }

        [Test]
        public void EncodersRefuseWhatTheServerWouldRefuse()
        {
            var pose = new PoseMessage { Seq = 1, ClientTimeS = 1 };
            pose.Set(Device.Hmd, new DevicePose(new Vec3(0, 40, 0), Quat.Identity));
            Assert.AreEqual(EncodeError.InvalidValue, BinaryCodec.EncodePose(pose, new byte[Wire.PoseBinaryBytes]));
            pose.Set(Device.Hmd, new DevicePose(new Vec3(0, 1.6f, 0), new Quat(0, 0, 0, 2)));
            Assert.AreEqual(EncodeError.InvalidValue, BinaryCodec.EncodePose(pose, new byte[Wire.PoseBinaryBytes]));
            Assert.AreEqual(EncodeError.BufferTooSmall, BinaryCodec.EncodePose(pose, new byte[10]));
            EncodeError e;
            Assert.IsNull(TextCodec.Encode(new PingMessage { ClientTimeS = double.NaN }, out e));
            Assert.AreEqual(EncodeError.InvalidValue, e);
        }

        [Test]
        public void TextEscapesOnlyWhatJsonRequires()
        {
            var m = new ErrorMessage { Code = ErrorCode.BadPose, Message = "q\"\\\n é" };
            EncodeError e;
            string text = TextCodec.Encode(m, out e);
            Assert.AreEqual("{\"type\":\"error\",\"code\":\"bad_pose\",\"message\":\"q\\\"\\\\\\u000a é\"}", text);
            byte[] bytes = Encoding.UTF8.GetBytes(text);
            Assert.AreEqual(m.Message, ((ErrorMessage)TextCodec.DecodeServer(bytes, bytes.Length).Value).Message);
        }

        [Test]
        public void ReconnectsAfterTheCloseCodesTheSpecLetsAClientRetry()
        {
            // The same codes as the Python, C++ and web clients (proto/spec/wire.json "reconnect").
            foreach (int code in new[] { 1001, 1011, 4100, 4101, 4102, 4103, 4200, 4299, 4902 })
                Assert.IsTrue(ReconnectPolicy.ShouldReconnect(code), code.ToString());
            Assert.IsTrue(ReconnectPolicy.ShouldReconnect(null), "dropped without a close frame");
            foreach (int code in new[] { 1000, 1002, 1007, 1008, 1009, 4000, 4001, 4004, 4007, 4008, 4099, 4900, 4901 })
                Assert.IsFalse(ReconnectPolicy.ShouldReconnect(code), code.ToString());
            var policy = new ReconnectPolicy();
            Assert.AreEqual(0.5, policy.Delay(0, 0.5).TotalSeconds, 1e-9);
            Assert.AreEqual(4.0, policy.Delay(3, 0.5).TotalSeconds, 1e-9);
            Assert.AreEqual(15.0, policy.Delay(20, 0.5).TotalSeconds, 1e-9);
            Assert.AreEqual(0.375, policy.Delay(0, 0.0).TotalSeconds, 1e-9);
        }
    }
}
