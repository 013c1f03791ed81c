using System.Globalization;
using System.Text;

namespace Embody.Client.Json
{
    // Writes the protocol's canonical JSON: keys in the order the caller gives, no whitespace,
    // shortest round-trip numbers (ShortestNumber), strings escaped as JSON requires and no more
    // (", \ and control characters; everything else as UTF-8), as the C++ encoder does.
    public sealed class JsonWriter
    {
        private readonly StringBuilder sb_ = new StringBuilder(256);
        private bool first_ = true;

        // False once a NaN or ±Infinity was given (JSON has neither; it was written as 0).
        public bool Valid { get; private set; } = true;

        public override string ToString() => sb_.ToString();

        private void Comma()
        {
            if (!first_)
                sb_.Append(',');
            first_ = false;
        }

        public JsonWriter BeginObject()
        {
            Comma();
            sb_.Append('{');
            first_ = true;
            return this;
        }

        public JsonWriter EndObject()
        {
            sb_.Append('}');
            first_ = false;
            return this;
        }

        public JsonWriter BeginArray()
        {
            Comma();
            sb_.Append('[');
            first_ = true;
            return this;
        }

        public JsonWriter EndArray()
        {
            sb_.Append(']');
            first_ = false;
            return this;
        }

        public JsonWriter Key(string key)
        {
            Comma();
            Quoted(key);
            sb_.Append(':');
            first_ = true;  // the value that follows takes no comma
            return this;
        }

        public JsonWriter String(string s)
        {
            Comma();
            Quoted(s);
            return this;
        }

        public JsonWriter Integer(long v)
        {
            Comma();
            sb_.Append(v.ToString(CultureInfo.InvariantCulture));
            return this;
        }

        public JsonWriter Number(double v)
        {
            Comma();
            if (double.IsNaN(v) || double.IsInfinity(v))
            {
                Valid = false;
                v = 0;
            }
            sb_.Append(ShortestNumber.Format(v));
            return this;
        }

        public JsonWriter Number(float v)
        {
            Comma();
            if (float.IsNaN(v) || float.IsInfinity(v))
            {
                Valid = false;
                v = 0;
            }
            sb_.Append(ShortestNumber.Format(v));
            return this;
        }

        public JsonWriter Vec3(Vec3 v)
        {
            BeginArray();
            Number(v.X).Number(v.Y).Number(v.Z);
            return EndArray();
        }

        public JsonWriter Quat(Quat q)
        {
            BeginArray();
            Number(q.X).Number(q.Y).Number(q.Z).Number(q.W);
            return EndArray();
        }

        private void Quoted(string s)
        {
            sb_.Append('"');
            foreach (char c in s)
            {
                if (c == '"')
                    sb_.Append("\\\"");
                else if (c == '\\')
                    sb_.Append("\\\\");
                else if (c < 0x20)
                    sb_.Append("\\u00").Append("0123456789abcdef"[c >> 4]).Append("0123456789abcdef"[c & 15]);
                else
                    sb_.Append(c);
            }
            sb_.Append('"');
        }
    }
}
