using System;
using System.Collections.Generic;
using System.Linq;
using System.Security.Cryptography;
using System.Text;
using Embody.Client.Json;
using NUnit.Framework;

namespace Embody.Client.Tests
{
    // Every golden vector of proto/vectors (read by the C++, TypeScript and Python suites too)
    // must decode to its "expect" or be refused with its "error"; canonical ones must re-encode to
    // the file byte for byte (binary and text alike, as the C++ suite checks).
    [TestFixture]
    public class VectorTests
    {
        [Test]
        public void IndexIsForThisProtocolVersion()
        {
            JsonValue index = VectorFiles.Index();
            Assert.AreEqual((double)Wire.ProtocolVersion, index.Get("protocol_version").Number);
            Assert.Greater(index.Get("vectors").Items.Count, 60);
        }

        [Test]
        public void EveryVectorGivesItsExpectedResult()
        {
            List<JsonValue> vectors = VectorFiles.Index().Get("vectors").Items;
            var failures = new List<string>();
            int decoded = 0, refused = 0, canonical = 0;
            foreach (JsonValue v in vectors)
            {
                string name = v.Get("name").String;
                string failure = Check(v, ref decoded, ref refused, ref canonical);
                if (failure != null)
                    failures.Add(name + ": " + failure);
            }
            Console.WriteLine("csharp vectors: {0} read from {1}: {2} decoded as expected ({3} re-encoded byte for byte), " +
                              "{4} refused with the expected error", vectors.Count, VectorFiles.Dir(), decoded, canonical, refused);
            Assert.IsEmpty(failures, string.Join("\n", failures));
            Assert.AreEqual(vectors.Count, decoded + refused);
        }

        private static string Check(JsonValue v, ref int decoded, ref int refused, ref int canonical)
        {
            byte[] data = VectorFiles.Read(v.Get("file").String);
            string decoder = v.Get("decoder").String;
            DecodeError error;
            string encoded;
            byte[] reencoded;
            JsonValue actual = Decode(decoder, data, out error, out encoded, out reencoded);
            JsonValue expectedError = v.Get("error");
            if (expectedError != null)
            {
                if (error == DecodeError.None)
                    return "decoded, expected " + expectedError.String;
                if (WireText.Name(error) != expectedError.String)
                    return "refused with " + WireText.Name(error) + ", expected " + expectedError.String;
                ++refused;
                return null;
            }
            if (error != DecodeError.None)
                return "refused with " + WireText.Name(error);
            string difference = JsonCompare.Difference(actual, v.Get("expect"));
            if (difference != null)
                return difference;
            ++decoded;
            JsonValue isCanonical = v.Get("canonical");
            if (isCanonical == null || !isCanonical.Bool || decoder == "token")
                return null;
            byte[] again = reencoded ?? Encoding.UTF8.GetBytes(encoded);
            if (!again.SequenceEqual(data))
                return "re-encoded bytes differ: " + (encoded ?? BitConverter.ToString(again));
            ++canonical;
            return null;
        }

        // The decoded value in the vectors' "expect" shape, its canonical encoding (text, or bytes
        // for binary messages), or the decode error.
        private static JsonValue Decode(string decoder, byte[] data, out DecodeError error, out string text, out byte[] bytes)
        {
            text = null;
            bytes = null;
            EncodeError encodeError;
            switch (decoder)
            {
                case "pose_binary":
                {
                    Decoded<PoseMessage> d = BinaryCodec.DecodePose(data, data.Length);
                    error = d.Error;
                    if (!d.Ok)
                        return null;
                    bytes = new byte[Wire.PoseBinaryBytes];
                    Assert.AreEqual(EncodeError.None, BinaryCodec.EncodePose(d.Value, bytes));
                    return JsonCompare.Parse(TextCodec.Encode(d.Value, out encodeError));
                }
                case "frame":
                {
                    Decoded<Frame> d = BinaryCodec.DecodeFrame(data, data.Length);
                    error = d.Error;
                    if (!d.Ok)
                        return null;
                    bytes = BinaryCodec.EncodeFrame(d.Value, out encodeError);
                    return JsonCompare.Parse(FrameDebugForm(d.Value));
                }
                case "client_text":
                {
                    Decoded<ClientMessage> d = TextCodec.DecodeClient(data, data.Length);
                    error = d.Error;
                    if (!d.Ok)
                        return null;
                    text = TextCodec.Encode(d.Value, out encodeError);
                    return JsonCompare.Parse(text);
                }
                case "server_text":
                {
                    Decoded<ServerMessage> d = TextCodec.DecodeServer(data, data.Length);
                    error = d.Error;
                    if (!d.Ok)
                        return null;
                    text = TextCodec.Encode(d.Value, out encodeError);
                    return JsonCompare.Parse(text);
                }
                case "token":
                {
                    Decoded<JoinToken> d = JoinToken.Parse(Encoding.UTF8.GetString(data));
                    error = d.Error;
                    if (!d.Ok)
                        return null;
                    var w = new JsonWriter().BeginObject();
                    w.Key("room").String(d.Value.Room).Key("user").String(d.Value.User);
                    w.Key("expiry").Integer((long)d.Value.Expiry).Key("signature").String(d.Value.Signature);
                    w.Key("signing_input").String(d.Value.SigningInput).EndObject();
                    return JsonCompare.Parse(w.ToString());
                }
                default:
                    Assert.Fail("unknown decoder " + decoder);
                    error = DecodeError.None;
                    return null;
            }
        }

        // {"type":"frame","tick","t","avatars":[{"id","last_seq","root","rotations","feet",
        //  "step_progress"?,"com"?,"cop"?}]}: the vectors' debug form of a frame.
        private static string FrameDebugForm(Frame f)
        {
            var w = new JsonWriter().BeginObject().Key("type").String("frame").Key("tick").Integer(f.Tick);
            w.Key("t").Number(f.ServerTimeS).Key("avatars").BeginArray();
            foreach (AvatarState a in f.Avatars)
            {
                w.BeginObject().Key("id").Integer(a.AvatarId).Key("last_seq").Integer(a.LastSeq);
                w.Key("root").Vec3(a.RootPositionWs).Key("rotations").BeginArray();
                foreach (Quat q in a.RotationsLs)
                    w.Quat(q);
                w.EndArray().Key("feet").BeginArray().Integer((int)a.Feet[0]).Integer((int)a.Feet[1]).EndArray();
                if (a.StepProgress != null)
                    w.Key("step_progress").BeginArray().Number(a.StepProgress[0]).Number(a.StepProgress[1]).EndArray();
                if (a.ComWs.HasValue)
                    w.Key("com").Vec3(a.ComWs.Value).Key("cop").Vec3(a.CopWs.Value);
                w.EndObject();
            }
            return w.EndArray().EndObject().ToString();
        }

        [Test]
        public void TokenValidCarriesTheHmacOfItsSigningInputAndIsReproduced()
        {
            JsonValue v = VectorFiles.Index().Get("vectors").Items.First(x => x.Get("name").String == "token_valid");
            string text = Encoding.UTF8.GetString(VectorFiles.Read(v.Get("file").String));
            Decoded<JoinToken> token = JoinToken.Parse(text);
            Assert.IsTrue(token.Ok);
            byte[] key = Encoding.UTF8.GetBytes(v.Get("hmac_key").String);
            using (var hmac = new HMACSHA256(key))
            {
                byte[] mac = hmac.ComputeHash(Encoding.ASCII.GetBytes(token.Value.SigningInput));
                Assert.AreEqual(v.Get("hmac_sha256_hex").String, BitConverter.ToString(mac).Replace("-", "").ToLowerInvariant());
            }
            Assert.AreEqual(text, JoinToken.Make(key, token.Value.Room, token.Value.User, token.Value.Expiry));
        }

        [Test]
        public void BinaryPoseAndItsJsonFormDecodeToTheSameValue()
        {
            byte[] bin = VectorFiles.Read("pose_binary_all_devices.bin");
            byte[] json = VectorFiles.Read("pose_json_all_devices.txt");
            EncodeError e;
            string a = TextCodec.Encode(BinaryCodec.DecodePose(bin, bin.Length).Value, out e);
            string b = TextCodec.Encode(TextCodec.DecodeClient(json, json.Length).Value, out e);
            Assert.IsNull(JsonCompare.Difference(JsonCompare.Parse(a), JsonCompare.Parse(b)));
        }
    }
}
