using System.Collections.Generic;

namespace Embody.Client.Json
{
    public enum JsonKind : byte
    {
        Null,
        Bool,
        Number,
        String,
        Array,
        Object,
    }

    // A parsed JSON value (JsonParser). Numbers keep whether their literal was an integer (no
    // fraction, no exponent), because the protocol refuses 1.0 where it wants an integer.
    public sealed class JsonValue
    {
        public JsonKind Kind { get; private set; }
        public bool Bool { get; private set; }
        public double Number { get; private set; }
        public bool IsIntegerLiteral { get; private set; }
        public string String { get; private set; }
        // Elements of an array, in order.
        public readonly List<JsonValue> Items;
        // Members of an object, in document order; Get finds the last one of a name, as
        // nlohmann-json and Python's json module do with duplicate keys.
        public readonly List<KeyValuePair<string, JsonValue>> Members;

        private JsonValue(JsonKind kind)
        {
            Kind = kind;
            if (kind == JsonKind.Array)
                Items = new List<JsonValue>();
            if (kind == JsonKind.Object)
                Members = new List<KeyValuePair<string, JsonValue>>();
        }

        public static readonly JsonValue Null = new JsonValue(JsonKind.Null);
        public static JsonValue FromBool(bool b) => new JsonValue(JsonKind.Bool) { Bool = b };
        public static JsonValue FromString(string s) => new JsonValue(JsonKind.String) { String = s };
        public static JsonValue FromNumber(double v, bool integerLiteral) =>
            new JsonValue(JsonKind.Number) { Number = v, IsIntegerLiteral = integerLiteral };
        public static JsonValue NewArray() => new JsonValue(JsonKind.Array);
        public static JsonValue NewObject() => new JsonValue(JsonKind.Object);

        // The member called key, or null when absent (a member whose value is JSON null is
        // returned as JsonValue.Null).
        public JsonValue Get(string key)
        {
            if (Members == null)
                return null;
            for (int i = Members.Count - 1; i >= 0; --i)
                if (Members[i].Key == key)
                    return Members[i].Value;
            return null;
        }

        public bool Has(string key) => Get(key) != null;
    }
}
