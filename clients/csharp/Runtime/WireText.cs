namespace Embody.Client
{
    // The stable strings of the wire's enums (the names in proto/spec/wire.json), both ways.
    public static class WireText
    {
        public static string Name(DecodeError e) => Wire.DecodeErrorNames[(int)e];
        public static string Name(EncodeError e) => Wire.EncodeErrorNames[(int)e];
        public static string Name(ErrorCode e) => Wire.ErrorCodeNames[(int)e];
        public static string Name(Sex s) => Wire.SexNames[(int)s];
        public static string Name(Device d) => Wire.DeviceNames[(int)d];

        // The close code's name ("going_away", "rate_limited", ...), or its number when unknown.
        public static string CloseName(int code)
        {
            string name;
            return Wire.CloseCodeNames.TryGetValue(code, out name) ? name : code.ToString();
        }

        public static bool TryParseErrorCode(string text, out ErrorCode code)
        {
            int i = IndexOf(Wire.ErrorCodeNames, text);
            code = (ErrorCode)(i < 0 ? 0 : i);
            return i >= 0;
        }

        public static bool TryParseSex(string text, out Sex sex)
        {
            int i = IndexOf(Wire.SexNames, text);
            sex = (Sex)(i < 0 ? 0 : i);
            return i >= 0;
        }

        internal static int IndexOf(System.Collections.Generic.IReadOnlyList<string> names, string text)
        {
            for (int i = 0; i < names.Count; ++i)
                if (names[i] == text)
                    return i;
            return -1;
        }
    }
}
