using System;
using System.Globalization;
using System.Text;

namespace Embody.Client.Json
{
    // A strict RFC 8259 parser for the protocol's control messages. .NET Standard 2.1 has no JSON
    // library (System.Text.Json is a separate package, absent from Mono and from Unity without
    // extra DLLs), and the protocol needs rules a general library does not give: integers told
    // from 1.0, invalid UTF-8 refused, numbers that overflow a double refused. It never throws on
    // input: TryParse returns false for anything that is not one JSON value.
    public static class JsonParser
    {
        // Nesting deeper than this is refused; the protocol's messages nest at most 5 deep.
        public const int MaxDepth = 64;

        private static readonly UTF8Encoding StrictUtf8 = new UTF8Encoding(false, true);

        // Decodes UTF-8 (refusing invalid sequences) and parses; false on any error.
        public static bool TryParse(byte[] utf8, int count, out JsonValue value)
        {
            value = null;
            string text;
            try
            {
                text = StrictUtf8.GetString(utf8, 0, count);
            }
            catch (ArgumentException)
            {
                return false;  // DecoderFallbackException: invalid UTF-8
            }
            return TryParse(text, out value);
        }

        public static bool TryParse(string text, out JsonValue value)
        {
            var p = new Cursor(text);
            p.SkipSpace();
            value = p.ParseValue(0);
            if (value == null)
                return false;
            p.SkipSpace();
            if (p.Pos != text.Length)
            {
                value = null;
                return false;
            }
            return true;
        }

        private sealed class Cursor
        {
            private readonly string s_;
            public int Pos;

            public Cursor(string s)
            {
                s_ = s;
            }

            public void SkipSpace()
            {
                while (Pos < s_.Length)
                {
                    char c = s_[Pos];
                    if (c != ' ' && c != '\t' && c != '\n' && c != '\r')
                        return;
                    ++Pos;
                }
            }

            private bool Literal(string word)
            {
                if (string.CompareOrdinal(s_, Pos, word, 0, word.Length) != 0)
                    return false;
                Pos += word.Length;
                return true;
            }

            // Null (the C# null, not JsonValue.Null) on error.
            public JsonValue ParseValue(int depth)
            {
                if (Pos >= s_.Length || depth > MaxDepth)
                    return null;
                char c = s_[Pos];
                switch (c)
                {
                    case '{': return ParseObject(depth);
                    case '[': return ParseArray(depth);
                    case '"':
                        string str = ParseString();
                        return str == null ? null : JsonValue.FromString(str);
                    case 't': return Literal("true") ? JsonValue.FromBool(true) : null;
                    case 'f': return Literal("false") ? JsonValue.FromBool(false) : null;
                    case 'n': return Literal("null") ? JsonValue.Null : null;
                    default: return c == '-' || (c >= '0' && c <= '9') ? ParseNumber() : null;
                }
            }

            private JsonValue ParseObject(int depth)
            {
                var obj = JsonValue.NewObject();
                ++Pos;  // {
                SkipSpace();
                if (Pos < s_.Length && s_[Pos] == '}')
                {
                    ++Pos;
                    return obj;
                }
                while (true)
                {
                    SkipSpace();
                    if (Pos >= s_.Length || s_[Pos] != '"')
                        return null;
                    string key = ParseString();
                    if (key == null)
                        return null;
                    SkipSpace();
                    if (Pos >= s_.Length || s_[Pos] != ':')
                        return null;
                    ++Pos;
                    SkipSpace();
                    JsonValue v = ParseValue(depth + 1);
                    if (v == null)
                        return null;
                    obj.Members.Add(new System.Collections.Generic.KeyValuePair<string, JsonValue>(key, v));
                    SkipSpace();
                    if (Pos >= s_.Length)
                        return null;
                    char c = s_[Pos++];
                    if (c == '}')
                        return obj;
                    if (c != ',')
                        return null;
                }
            }

            private JsonValue ParseArray(int depth)
            {
                var array = JsonValue.NewArray();
                ++Pos;  // [
                SkipSpace();
                if (Pos < s_.Length && s_[Pos] == ']')
                {
                    ++Pos;
                    return array;
                }
                while (true)
                {
                    SkipSpace();
                    JsonValue v = ParseValue(depth + 1);
                    if (v == null)
                        return null;
                    array.Items.Add(v);
                    SkipSpace();
                    if (Pos >= s_.Length)
                        return null;
                    char c = s_[Pos++];
                    if (c == ']')
                        return array;
                    if (c != ',')
                        return null;
                }
            }

            private static int Hex(char c)
            {
                if (c >= '0' && c <= '9')
                    return c - '0';
                if (c >= 'a' && c <= 'f')
                    return c - 'a' + 10;
                if (c >= 'A' && c <= 'F')
                    return c - 'A' + 10;
                return -1;
            }

            private int ParseHex4()
            {
                if (Pos + 4 > s_.Length)
                    return -1;
                int v = 0;
                for (int i = 0; i < 4; ++i)
                {
                    int h = Hex(s_[Pos + i]);
                    if (h < 0)
                        return -1;
                    v = v * 16 + h;
                }
                Pos += 4;
                return v;
            }

            // The string at Pos (which is '"'), unescaped; null on error. Escaped surrogates must
            // pair up (a lone one is not a character, and nlohmann-json refuses it too).
            private string ParseString()
            {
                ++Pos;
                var sb = new StringBuilder();
                while (true)
                {
                    if (Pos >= s_.Length)
                        return null;
                    char c = s_[Pos++];
                    if (c == '"')
                        return sb.ToString();
                    if (c < 0x20)
                        return null;
                    if (c != '\\')
                    {
                        sb.Append(c);
                        continue;
                    }
                    if (Pos >= s_.Length)
                        return null;
                    char e = s_[Pos++];
                    switch (e)
                    {
                        case '"': sb.Append('"'); break;
                        case '\\': sb.Append('\\'); break;
                        case '/': sb.Append('/'); break;
                        case 'b': sb.Append('\b'); break;
                        case 'f': sb.Append('\f'); break;
                        case 'n': sb.Append('\n'); break;
                        case 'r': sb.Append('\r'); break;
                        case 't': sb.Append('\t'); break;
                        case 'u':
                            int u = ParseHex4();
                            if (u < 0 || (u >= 0xDC00 && u <= 0xDFFF))
                                return null;
                            if (u >= 0xD800 && u <= 0xDBFF)
                            {
                                if (!Literal("\\u"))
                                    return null;
                                int low = ParseHex4();
                                if (low < 0xDC00 || low > 0xDFFF)
                                    return null;
                                sb.Append((char)u).Append((char)low);
                            }
                            else
                            {
                                sb.Append((char)u);
                            }
                            break;
                        default: return null;
                    }
                }
            }

            private bool Digits()
            {
                int start = Pos;
                while (Pos < s_.Length && s_[Pos] >= '0' && s_[Pos] <= '9')
                    ++Pos;
                return Pos > start;
            }

            private JsonValue ParseNumber()
            {
                int start = Pos;
                bool integer = true;
                if (s_[Pos] == '-')
                    ++Pos;
                if (Pos < s_.Length && s_[Pos] == '0')
                    ++Pos;  // a leading zero stands alone
                else if (!Digits())
                    return null;
                if (Pos < s_.Length && s_[Pos] == '.')
                {
                    ++Pos;
                    integer = false;
                    if (!Digits())
                        return null;
                }
                if (Pos < s_.Length && (s_[Pos] == 'e' || s_[Pos] == 'E'))
                {
                    ++Pos;
                    integer = false;
                    if (Pos < s_.Length && (s_[Pos] == '+' || s_[Pos] == '-'))
                        ++Pos;
                    if (!Digits())
                        return null;
                }
                double v;
                try
                {
                    v = double.Parse(s_.Substring(start, Pos - start), NumberStyles.Float,
                                     CultureInfo.InvariantCulture);
                }
                catch (OverflowException)
                {
                    return null;  // .NET Framework and Mono throw on 1e999
                }
                if (double.IsInfinity(v) || double.IsNaN(v))
                    return null;  // .NET Core returns ±Infinity for 1e999
                return JsonValue.FromNumber(v, integer);
            }
        }
    }
}
