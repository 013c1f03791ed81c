using System;
using System.IO;
using Embody.Client.Json;
using NUnit.Framework;

namespace Embody.Client.Tests
{
    // Finds proto/vectors: EMBODY_PROTO_VECTORS_DIR when set (as for the C++, TypeScript and
    // Python suites), else the nearest proto/vectors above the test assembly or the working
    // directory (the package inside the Embody repository).
    internal static class VectorFiles
    {
        public static string Dir()
        {
            string env = Environment.GetEnvironmentVariable("EMBODY_PROTO_VECTORS_DIR");
            if (!string.IsNullOrEmpty(env))
                return env;
            foreach (string start in new[] { AppDomain.CurrentDomain.BaseDirectory, Environment.CurrentDirectory })
            {
                for (var d = new DirectoryInfo(start); d != null; d = d.Parent)
                {
                    string candidate = Path.Combine(d.FullName, "proto", "vectors");
                    if (File.Exists(Path.Combine(candidate, "index.json")))
                        return candidate;
                }
            }
            Assert.Fail("proto/vectors not found: set EMBODY_PROTO_VECTORS_DIR");
            return null;
        }

        public static byte[] Read(string file) => File.ReadAllBytes(Path.Combine(Dir(), file));

        public static JsonValue Index()
        {
            JsonValue index;
            byte[] bytes = Read("index.json");
            Assert.IsTrue(JsonParser.TryParse(bytes, bytes.Length, out index), "index.json parses");
            return index;
        }
    }
}
