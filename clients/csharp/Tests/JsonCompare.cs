using System;
using System.Linq;
using Embody.Client.Json;

namespace Embody.Client.Tests
{
    // Compares decoded values with the vectors' "expect" (proto/vectors/README.md): same keys,
    // same strings and booleans, numbers within 1e-6 relative.
    internal static class JsonCompare
    {
        // Null when equal, else the path where they differ.
        public static string Difference(JsonValue actual, JsonValue expected, string path = "$")
        {
            if (actual.Kind != expected.Kind)
                return path + ": " + actual.Kind + " vs " + expected.Kind;
            switch (expected.Kind)
            {
                case JsonKind.Null: return null;
                case JsonKind.Bool: return actual.Bool == expected.Bool ? null : path + ": bool";
                case JsonKind.String:
                    return actual.String == expected.String ? null : path + ": \"" + actual.String + "\" vs \"" + expected.String + "\"";
                case JsonKind.Number:
                    return Math.Abs(actual.Number - expected.Number) <= 1e-6 * Math.Max(1.0, Math.Abs(expected.Number))
                               ? null
                               : path + ": " + actual.Number.ToString("R") + " vs " + expected.Number.ToString("R");
                case JsonKind.Array:
                    if (actual.Items.Count != expected.Items.Count)
                        return path + ": length " + actual.Items.Count + " vs " + expected.Items.Count;
                    for (int i = 0; i < expected.Items.Count; ++i)
                    {
                        string d = Difference(actual.Items[i], expected.Items[i], path + "[" + i + "]");
                        if (d != null)
                            return d;
                    }
                    return null;
                default:
                    var a = actual.Members.Select(m => m.Key).Distinct().OrderBy(k => k, StringComparer.Ordinal).ToArray();
                    var e = expected.Members.Select(m => m.Key).Distinct().OrderBy(k => k, StringComparer.Ordinal).ToArray();
                    if (!a.SequenceEqual(e))
                        return path + ": keys [" + string.Join(",", a) + "] vs [" + string.Join(",", e) + "]";
                    foreach (string k in e)
                    {
                        string d = Difference(actual.Get(k), expected.Get(k), path + "." + k);
                        if (d != null)
                            return d;
                    }
                    return null;
            }
        }

        public static JsonValue Parse(string text)
        {
            JsonValue v;
            if (!JsonParser.TryParse(text, out v))
                throw new ArgumentException("not JSON: " + text);
            return v;
        }
    }
}
