using System;
using System.Text;
using Embody.Client.Json;

namespace Embody.Client
{
    // The JSON control messages (docs/protocol.md §3). Decoders follow the C++ codec's rules and
    // check order (proto/src/text.cpp): unknown fields ignored, an optional field given as null is
    // absent, integers without fraction or exponent, numbers finite. They never throw on input.
    // Encoders write the canonical form: keys in the spec's order, no whitespace, shortest numbers.
    public static class TextCodec
    {
        // ---- Decoding --------------------------------------------------------------------------

        // Client → server: join, calibrate, leave, pose, ping. count is the UTF-8 byte length.
        public static Decoded<ClientMessage> DecodeClient(byte[] utf8, int count)
        {
            JsonValue doc;
            string type;
            DecodeError e = Envelope(utf8, count, Wire.MaxClientMessageBytes, true, out doc, out type);
            if (e != DecodeError.None)
                return Decoded<ClientMessage>.Fail(e);
            ClientMessage m = null;
            switch (type)
            {
                case "join": e = ReadJoin(doc, out m); break;
                case "calibrate": e = ReadCalibrate(doc, out m); break;
                case "leave": m = new LeaveMessage(); break;
                case "pose": e = ReadPose(doc, out m); break;
                default:
                    var ping = new PingMessage();
                    e = GetNumber(doc, "t", out ping.ClientTimeS);
                    m = ping;
                    break;
            }
            return e == DecodeError.None ? Decoded<ClientMessage>.Success(m) : Decoded<ClientMessage>.Fail(e);
        }

        // Server → client: welcome, avatar_joined, avatar_updated, avatar_left, error, pong.
        public static Decoded<ServerMessage> DecodeServer(byte[] utf8, int count)
        {
            JsonValue doc;
            string type;
            DecodeError e = Envelope(utf8, count, Wire.MaxServerMessageBytes, false, out doc, out type);
            if (e != DecodeError.None)
                return Decoded<ServerMessage>.Fail(e);
            ServerMessage m = null;
            switch (type)
            {
                case "welcome": e = ReadWelcome(doc, out m); break;
                case "avatar_joined":
                    var joined = new AvatarJoinedMessage();
                    e = ReadAvatarField(doc, out joined.Avatar);
                    m = joined;
                    break;
                case "avatar_updated":
                    var updated = new AvatarUpdatedMessage();
                    e = ReadAvatarField(doc, out updated.Avatar);
                    m = updated;
                    break;
                case "avatar_left":
                    var left = new AvatarLeftMessage();
                    ulong id;
                    e = GetUint(doc, "id", 0xFFFF, out id);
                    if (e == DecodeError.None && id == 0)
                        e = DecodeError.OutOfRange;
                    left.Id = (ushort)id;
                    m = left;
                    break;
                case "error": e = ReadError(doc, out m); break;
                default:
                    var pong = new PongMessage();
                    e = GetNumber(doc, "t", out pong.ClientTimeS);
                    if (e == DecodeError.None)
                        e = GetNumber(doc, "server_t", out pong.ServerTimeS);
                    m = pong;
                    break;
            }
            return e == DecodeError.None ? Decoded<ServerMessage>.Success(m) : Decoded<ServerMessage>.Fail(e);
        }

        private static DecodeError Envelope(byte[] utf8, int count, int limit, bool toServer,
                                            out JsonValue doc, out string type)
        {
            type = null;
            doc = null;
            if (count > limit)
                return DecodeError.Oversized;
            if (!JsonParser.TryParse(utf8, count, out doc) || doc.Kind != JsonKind.Object)
                return DecodeError.BadJson;
            DecodeError e = GetString(doc, "type", out type);
            if (e != DecodeError.None)
                return e;
            bool client = WireText.IndexOf(Wire.ClientTextTypes, type) >= 0;
            bool server = WireText.IndexOf(Wire.ServerTextTypes, type) >= 0;
            if (!client && !server)
                return DecodeError.UnknownType;
            return client == toServer ? DecodeError.None : DecodeError.UnexpectedType;
        }

        // ---- Field readers: each returns None and sets out, or the error -------------------------

        private static bool Absent(JsonValue v) => v == null || v.Kind == JsonKind.Null;

        private static DecodeError GetNumber(JsonValue obj, string key, out double value)
        {
            value = 0;
            JsonValue v = obj.Get(key);
            if (v == null)
                return DecodeError.MissingField;
            if (v.Kind != JsonKind.Number)
                return DecodeError.WrongFieldType;
            value = v.Number;
            return DecodeError.None;
        }

        // Absent or null: value stays null. Otherwise a number within [lo, hi].
        private static DecodeError GetOptionalNumber(JsonValue obj, string key, double lo, double hi,
                                                     out float? value)
        {
            value = null;
            if (Absent(obj.Get(key)))
                return DecodeError.None;
            double d;
            DecodeError e = GetNumber(obj, key, out d);
            if (e != DecodeError.None)
                return e;
            if (d < lo || d > hi)
                return DecodeError.OutOfRange;
            value = (float)d;
            return DecodeError.None;
        }

        // Integers are written without fraction or exponent ("1", not "1.0").
        private static DecodeError GetUint(JsonValue obj, string key, ulong max, out ulong value)
        {
            value = 0;
            JsonValue v = obj.Get(key);
            if (v == null)
                return DecodeError.MissingField;
            if (v.Kind != JsonKind.Number || !v.IsIntegerLiteral)
                return DecodeError.WrongFieldType;
            if (v.Number < 0 || v.Number > max)
                return DecodeError.OutOfRange;
            value = (ulong)v.Number;
            return DecodeError.None;
        }

        private static DecodeError GetString(JsonValue obj, string key, out string value)
        {
            value = null;
            JsonValue v = obj.Get(key);
            if (v == null)
                return DecodeError.MissingField;
            if (v.Kind != JsonKind.String)
                return DecodeError.WrongFieldType;
            value = v.String;
            return DecodeError.None;
        }

        private static DecodeError GetNumbers(JsonValue obj, string key, double[] out_)
        {
            JsonValue v = obj.Get(key);
            if (v == null)
                return DecodeError.MissingField;
            if (v.Kind != JsonKind.Array)
                return DecodeError.WrongFieldType;
            if (v.Items.Count != out_.Length)
                return DecodeError.OutOfRange;
            for (int i = 0; i < out_.Length; ++i)
            {
                if (v.Items[i].Kind != JsonKind.Number)
                    return DecodeError.WrongFieldType;
                out_[i] = v.Items[i].Number;
            }
            return DecodeError.None;
        }

        private static DecodeError GetVec3(JsonValue obj, string key, double limit, out Vec3 value)
        {
            value = Vec3.Zero;
            var a = new double[3];
            DecodeError e = GetNumbers(obj, key, a);
            if (e != DecodeError.None)
                return e;
            foreach (double c in a)
                if (Math.Abs(c) > limit)
                    return DecodeError.OutOfRange;
            value = new Vec3((float)a[0], (float)a[1], (float)a[2]);
            return DecodeError.None;
        }

        private static DecodeError GetSex(JsonValue obj, string key, out Sex sex)
        {
            sex = Sex.Female;
            string s;
            DecodeError e = GetString(obj, key, out s);
            if (e != DecodeError.None)
                return e;
            return WireText.TryParseSex(s, out sex) ? DecodeError.None : DecodeError.OutOfRange;
        }

        private static bool ValidName(string s)
        {
            int bytes = Encoding.UTF8.GetByteCount(s);
            return bytes > 0 && bytes <= Wire.MaxNameBytes;
        }

        private static DecodeError ReadProfile(JsonValue obj, out BodyProfile profile)
        {
            profile = new BodyProfile();
            JsonValue p = obj.Get("profile");
            if (p == null)
                return DecodeError.MissingField;
            if (p.Kind != JsonKind.Object)
                return DecodeError.WrongFieldType;
            DecodeError e = GetSex(p, "sex", out profile.Sex);
            if (e != DecodeError.None)
                return e;
            double mass;
            if ((e = GetNumber(p, "mass_kg", out mass)) != DecodeError.None)
                return e;
            if (mass < Wire.MinMassKg || mass > Wire.MaxMassKg)
                return DecodeError.OutOfRange;
            profile.MassKg = (float)mass;
            return GetOptionalNumber(p, "height_m", Wire.MinHeightM, Wire.MaxHeightM, out profile.HeightM);
        }

        private static DecodeError ReadJoin(JsonValue j, out ClientMessage message)
        {
            var m = new JoinMessage();
            message = m;
            ulong version;
            DecodeError e = GetUint(j, "version", 0xFFFFFFFF, out version);
            if (e != DecodeError.None)
                return e;
            if (version != Wire.ProtocolVersion)
                return DecodeError.BadVersion;
            m.Version = (uint)version;
            if ((e = GetString(j, "room", out m.Room)) != DecodeError.None)
                return e;
            if (!JoinToken.IsIdentifier(m.Room))
                return DecodeError.OutOfRange;
            if ((e = GetString(j, "name", out m.Name)) != DecodeError.None)
                return e;
            if (!ValidName(m.Name))
                return DecodeError.OutOfRange;
            if (!Absent(j.Get("token")))
            {
                if ((e = GetString(j, "token", out m.Token)) != DecodeError.None)
                    return e;
                if (Encoding.UTF8.GetByteCount(m.Token) > Wire.MaxTokenBytes)
                    return DecodeError.OutOfRange;
            }
            if ((e = ReadOptionalAvatar(j, out m.Avatar)) != DecodeError.None)
                return e;
            return ReadProfile(j, out m.Profile);
        }

        private static DecodeError ReadCalibrate(JsonValue j, out ClientMessage message)
        {
            var m = new CalibrateMessage();
            message = m;
            DecodeError e;
            if (!Absent(j.Get("sex")))
            {
                Sex sex;
                if ((e = GetSex(j, "sex", out sex)) != DecodeError.None)
                    return e;
                m.Sex = sex;
            }
            if ((e = GetOptionalNumber(j, "mass_kg", Wire.MinMassKg, Wire.MaxMassKg, out m.MassKg)) != DecodeError.None)
                return e;
            if ((e = GetOptionalNumber(j, "height_m", Wire.MinHeightM, Wire.MaxHeightM, out m.HeightM)) != DecodeError.None)
                return e;
            JsonValue p = j.Get("proportions");
            if (Absent(p))
                return DecodeError.None;
            if (p.Kind != JsonKind.Object)
                return DecodeError.WrongFieldType;
            var proportions = new Proportions();
            for (int i = 0; i < Proportions.Keys.Length; ++i)
            {
                double v;
                if ((e = GetNumber(p, Proportions.Keys[i], out v)) != DecodeError.None)
                    return e;
                if (v < 0.0 || v > 1.0)
                    return DecodeError.OutOfRange;
                proportions.Set(i, (float)v);
            }
            if (!proportions.IsValid())
                return DecodeError.OutOfRange;
            m.Proportions = proportions;
            return DecodeError.None;
        }

        private static DecodeError ReadPose(JsonValue j, out ClientMessage message)
        {
            var m = new PoseMessage();
            message = m;
            ulong seq;
            DecodeError e = GetUint(j, "seq", 0xFFFFFFFF, out seq);
            if (e != DecodeError.None)
                return e;
            m.Seq = (uint)seq;
            if ((e = GetNumber(j, "t", out m.ClientTimeS)) != DecodeError.None)
                return e;
            if (m.ClientTimeS < 0)
                return DecodeError.OutOfRange;
            for (int i = 0; i < Wire.DeviceCount; ++i)
            {
                JsonValue d = j.Get(Wire.DeviceNames[i]);
                if (Absent(d))
                    continue;
                if (d.Kind != JsonKind.Object)
                    return DecodeError.WrongFieldType;
                Vec3 p;
                if ((e = GetVec3(d, "p", Wire.MaxPositionAbsM, out p)) != DecodeError.None)
                    return e;
                var q = new double[4];
                if ((e = GetNumbers(d, "q", q)) != DecodeError.None)
                    return e;
                double norm = Math.Sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
                if (Math.Abs(norm - 1.0) > Wire.UnitQuaternionTolerance)
                    return DecodeError.NonUnitQuaternion;
                m.Set((Device)i, new DevicePose(p, new Quat((float)q[0], (float)q[1], (float)q[2], (float)q[3])));
            }
            return DecodeError.None;
        }

        private static DecodeError ReadAvatar(JsonValue a, out AvatarInfo avatar)
        {
            avatar = new AvatarInfo();
            if (a.Kind != JsonKind.Object)
                return DecodeError.WrongFieldType;
            ulong id;
            DecodeError e = GetUint(a, "id", 0xFFFF, out id);
            if (e != DecodeError.None)
                return e;
            if (id == 0)
                return DecodeError.OutOfRange;
            avatar.Id = (ushort)id;
            if ((e = GetString(a, "name", out avatar.Name)) != DecodeError.None)
                return e;
            if (!ValidName(avatar.Name))
                return DecodeError.OutOfRange;
            if ((e = ReadProfile(a, out avatar.Profile)) != DecodeError.None)
                return e;
            JsonValue sk = a.Get("skeleton");
            if (sk == null)
                return DecodeError.MissingField;
            if (sk.Kind != JsonKind.Array)
                return DecodeError.WrongFieldType;
            if (sk.Items.Count != Wire.JointCount)
                return DecodeError.OutOfRange;
            for (int i = 0; i < Wire.JointCount; ++i)
            {
                JsonValue bone = sk.Items[i];
                if (bone.Kind != JsonKind.Object)
                    return DecodeError.WrongFieldType;
                string name;
                if ((e = GetString(bone, "name", out name)) != DecodeError.None)
                    return e;
                if (name != Wire.JointNames[i])
                    return DecodeError.OutOfRange;
                JsonValue parent = bone.Get("parent");
                if (parent == null)
                    return DecodeError.MissingField;
                if (parent.Kind != JsonKind.Number || !parent.IsIntegerLiteral)
                    return DecodeError.WrongFieldType;
                if (parent.Number != Wire.JointParents[i])
                    return DecodeError.OutOfRange;
                if ((e = GetVec3(bone, "offset", Wire.MaxRestOffsetAbsM, out avatar.RestOffsetsLs[i])) != DecodeError.None)
                    return e;
            }
            if (a.Has("eyes"))
            {
                Vec3 eyes;
                if ((e = GetVec3(a, "eyes", Wire.MaxRestOffsetAbsM, out eyes)) != DecodeError.None)
                    return e;
                avatar.Eyes = eyes;
            }
            return ReadOptionalAvatar(a, out avatar.Avatar);
        }

        // The optional "avatar" (absent or null: none): 1 to Wire.MaxAvatarBytes UTF-8 bytes, no
        // control characters (C0 or DEL).
        private static DecodeError ReadOptionalAvatar(JsonValue obj, out string avatar)
        {
            avatar = null;
            if (Absent(obj.Get("avatar")))
                return DecodeError.None;
            string value;
            DecodeError e = GetString(obj, "avatar", out value);
            if (e != DecodeError.None)
                return e;
            int bytes = Encoding.UTF8.GetByteCount(value);
            if (bytes == 0 || bytes > Wire.MaxAvatarBytes)
                return DecodeError.OutOfRange;
            foreach (char c in value)
            {
                if (c < 0x20 || c == 0x7F)
                    return DecodeError.OutOfRange;
            }
            avatar = value;
            return DecodeError.None;
        }

        private static DecodeError ReadAvatarField(JsonValue j, out AvatarInfo avatar)
        {
            avatar = null;
            JsonValue a = j.Get("avatar");
            return a == null ? DecodeError.MissingField : ReadAvatar(a, out avatar);
        }

        private static DecodeError ReadWelcome(JsonValue j, out ServerMessage message)
        {
            var m = new WelcomeMessage();
            message = m;
            ulong u;
            DecodeError e = GetUint(j, "version", 0xFFFFFFFF, out u);
            if (e != DecodeError.None)
                return e;
            if (u != Wire.ProtocolVersion)
                return DecodeError.BadVersion;
            if ((e = GetUint(j, "avatar_id", 0xFFFF, out u)) != DecodeError.None)
                return e;
            if (u == 0)
                return DecodeError.OutOfRange;
            m.AvatarId = (ushort)u;
            if ((e = GetString(j, "room", out m.Room)) != DecodeError.None)
                return e;
            if (!JoinToken.IsIdentifier(m.Room))
                return DecodeError.OutOfRange;
            if ((e = GetUint(j, "tick_rate_hz", 0xFFFFFFFF, out u)) != DecodeError.None)
                return e;
            if (u < Wire.MinTickRateHz || u > Wire.MaxTickRateHz)
                return DecodeError.OutOfRange;
            m.TickRateHz = (uint)u;
            if ((e = GetNumber(j, "t", out m.ServerTimeS)) != DecodeError.None)
                return e;
            if (m.ServerTimeS < 0)
                return DecodeError.OutOfRange;
            JsonValue avatars = j.Get("avatars");
            if (avatars == null)
                return DecodeError.MissingField;
            if (avatars.Kind != JsonKind.Array)
                return DecodeError.WrongFieldType;
            if (avatars.Items.Count > Wire.MaxAvatarsPerFrame)
                return DecodeError.OutOfRange;
            foreach (JsonValue a in avatars.Items)
            {
                AvatarInfo info;
                if ((e = ReadAvatar(a, out info)) != DecodeError.None)
                    return e;
                m.Avatars.Add(info);
            }
            return DecodeError.None;
        }

        private static DecodeError ReadError(JsonValue j, out ServerMessage message)
        {
            var m = new ErrorMessage();
            message = m;
            string code;
            DecodeError e = GetString(j, "code", out code);
            if (e != DecodeError.None)
                return e;
            if (!WireText.TryParseErrorCode(code, out m.Code))
                return DecodeError.OutOfRange;
            if ((e = GetString(j, "message", out m.Message)) != DecodeError.None)
                return e;
            return Encoding.UTF8.GetByteCount(m.Message) > Wire.MaxErrorMessageBytes ? DecodeError.OutOfRange
                                                                                    : DecodeError.None;
        }

        // ---- Encoding --------------------------------------------------------------------------

        // The canonical JSON of any message, or null with InvalidValue when a number is NaN/±Inf.
        public static string Encode(ClientMessage message, out EncodeError error) =>
            Finish(Write(message), out error);

        public static string Encode(ServerMessage message, out EncodeError error) =>
            Finish(Write(message), out error);

        private static string Finish(JsonWriter w, out EncodeError error)
        {
            error = w.Valid ? EncodeError.None : EncodeError.InvalidValue;
            return w.Valid ? w.ToString() : null;
        }

        private static JsonWriter Begin(string type) =>
            new JsonWriter().BeginObject().Key("type").String(type);

        private static JsonWriter Write(ClientMessage message)
        {
            JsonWriter w = Begin(message.Type);
            var join = message as JoinMessage;
            if (join != null)
            {
                w.Key("version").Integer(join.Version).Key("room").String(join.Room).Key("name").String(join.Name);
                if (join.Token != null)
                    w.Key("token").String(join.Token);
                WriteProfile(w.Key("profile"), join.Profile);
                if (join.Avatar != null)
                    w.Key("avatar").String(join.Avatar);
            }
            var calibrate = message as CalibrateMessage;
            if (calibrate != null)
            {
                if (calibrate.Sex.HasValue)
                    w.Key("sex").String(WireText.Name(calibrate.Sex.Value));
                if (calibrate.MassKg.HasValue)
                    w.Key("mass_kg").Number(calibrate.MassKg.Value);
                if (calibrate.HeightM.HasValue)
                    w.Key("height_m").Number(calibrate.HeightM.Value);
                if (calibrate.Proportions != null)
                {
                    w.Key("proportions").BeginObject();
                    for (int i = 0; i < Proportions.Keys.Length; ++i)
                        w.Key(Proportions.Keys[i]).Number(calibrate.Proportions.Get(i));
                    w.EndObject();
                }
            }
            var pose = message as PoseMessage;
            if (pose != null)
            {
                w.Key("seq").Integer(pose.Seq).Key("t").Number(pose.ClientTimeS);
                for (int i = 0; i < Wire.DeviceCount; ++i)
                {
                    if (!pose.IsValid((Device)i))
                        continue;
                    w.Key(Wire.DeviceNames[i]).BeginObject();
                    w.Key("p").Vec3(pose.Devices[i].PositionWs).Key("q").Quat(pose.Devices[i].OrientationWs);
                    w.EndObject();
                }
            }
            var ping = message as PingMessage;
            if (ping != null)
                w.Key("t").Number(ping.ClientTimeS);
            return w.EndObject();
        }

        private static JsonWriter Write(ServerMessage message)
        {
            JsonWriter w = Begin(message.Type);
            var welcome = message as WelcomeMessage;
            if (welcome != null)
            {
                w.Key("version").Integer(Wire.ProtocolVersion).Key("avatar_id").Integer(welcome.AvatarId);
                w.Key("room").String(welcome.Room).Key("tick_rate_hz").Integer(welcome.TickRateHz);
                w.Key("t").Number(welcome.ServerTimeS).Key("avatars").BeginArray();
                foreach (var a in welcome.Avatars)
                    WriteAvatar(w, a);
                w.EndArray();
            }
            var joined = message as AvatarJoinedMessage;
            if (joined != null)
                WriteAvatar(w.Key("avatar"), joined.Avatar);
            var updated = message as AvatarUpdatedMessage;
            if (updated != null)
                WriteAvatar(w.Key("avatar"), updated.Avatar);
            var left = message as AvatarLeftMessage;
            if (left != null)
                w.Key("id").Integer(left.Id);
            var error = message as ErrorMessage;
            if (error != null)
                w.Key("code").String(WireText.Name(error.Code)).Key("message").String(error.Message);
            var pong = message as PongMessage;
            if (pong != null)
                w.Key("t").Number(pong.ClientTimeS).Key("server_t").Number(pong.ServerTimeS);
            return w.EndObject();
        }

        private static void WriteProfile(JsonWriter w, BodyProfile p)
        {
            w.BeginObject().Key("sex").String(WireText.Name(p.Sex)).Key("mass_kg").Number(p.MassKg);
            if (p.HeightM.HasValue)
                w.Key("height_m").Number(p.HeightM.Value);
            w.EndObject();
        }

        private static void WriteAvatar(JsonWriter w, AvatarInfo a)
        {
            w.BeginObject().Key("id").Integer(a.Id).Key("name").String(a.Name);
            WriteProfile(w.Key("profile"), a.Profile);
            w.Key("skeleton").BeginArray();
            for (int j = 0; j < Wire.JointCount; ++j)
            {
                w.BeginObject().Key("name").String(Wire.JointNames[j]).Key("parent").Integer(Wire.JointParents[j]);
                w.Key("offset").Vec3(a.RestOffsetsLs[j]).EndObject();
            }
            w.EndArray();
            if (a.Eyes.HasValue)
                w.Key("eyes").Vec3(a.Eyes.Value);
            if (a.Avatar != null)
                w.Key("avatar").String(a.Avatar);
            w.EndObject();
        }
    }
}
