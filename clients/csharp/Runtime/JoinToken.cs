using System;
using System.Security.Cryptography;
using System.Text;

namespace Embody.Client
{
    // A join token (docs/protocol.md §9): room "." user "." expiry "." base64url(HMAC-SHA256(
    // secret, "embody-join-v1|" room "|" user "|" expiry)), unpadded. Clients only pass tokens on;
    // parsing and signing are here for tools, tests and backends written in C#.
    public sealed class JoinToken
    {
        public const string SigningPrefix = "embody-join-v1|";

        public string Room;
        public string User;
        // Unix time, seconds.
        public ulong Expiry;
        // The signature as written (43 base64url characters).
        public string Signature;
        // The text the signature signs.
        public string SigningInput => MakeSigningInput(Room, User, Expiry);

        // 1–64 characters of [A-Za-z0-9_-] (rooms, users).
        public static bool IsIdentifier(string s)
        {
            if (string.IsNullOrEmpty(s) || s.Length > Wire.MaxIdentifierBytes)
                return false;
            foreach (char c in s)
                if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-'))
                    return false;
            return true;
        }

        public static string MakeSigningInput(string room, string user, ulong expiry) =>
            SigningPrefix + room + "|" + user + "|" + expiry.ToString(System.Globalization.CultureInfo.InvariantCulture);

        // Structure only (the server checks signature and expiry): BadToken for any defect,
        // Oversized above Wire.MaxTokenBytes.
        public static Decoded<JoinToken> Parse(string text)
        {
            if (Encoding.UTF8.GetByteCount(text) > Wire.MaxTokenBytes)
                return Decoded<JoinToken>.Fail(DecodeError.Oversized);
            string[] parts = text.Split('.');
            if (parts.Length != 4 || !IsIdentifier(parts[0]) || !IsIdentifier(parts[1]) || !IsExpiry(parts[2]))
                return Decoded<JoinToken>.Fail(DecodeError.BadToken);
            byte[] mac = parts[3].Length == 43 ? Base64UrlDecode(parts[3]) : null;
            if (mac == null || mac.Length != 32)
                return Decoded<JoinToken>.Fail(DecodeError.BadToken);
            return Decoded<JoinToken>.Success(new JoinToken
            {
                Room = parts[0],
                User = parts[1],
                Expiry = ulong.Parse(parts[2], System.Globalization.CultureInfo.InvariantCulture),
                Signature = parts[3],
            });
        }

        // Signs a token the way embody-server verifies it.
        public static string Make(byte[] secret, string room, string user, ulong expiry)
        {
            using (var hmac = new HMACSHA256(secret))
            {
                byte[] mac = hmac.ComputeHash(Encoding.ASCII.GetBytes(MakeSigningInput(room, user, expiry)));
                return room + "." + user + "." + expiry.ToString(System.Globalization.CultureInfo.InvariantCulture) +
                       "." + Base64UrlEncode(mac);
            }
        }

        // Decimal, no sign, no leading zeros, at most 12 digits.
        private static bool IsExpiry(string s)
        {
            if (s.Length == 0 || s.Length > 12 || (s.Length > 1 && s[0] == '0'))
                return false;
            foreach (char c in s)
                if (c < '0' || c > '9')
                    return false;
            return true;
        }

        public static string Base64UrlEncode(byte[] data) =>
            Convert.ToBase64String(data).TrimEnd('=').Replace('+', '-').Replace('/', '_');

        // Null on foreign characters, padding, impossible lengths or non-zero tail bits (only the
        // canonical spelling of some bytes is accepted).
        public static byte[] Base64UrlDecode(string text)
        {
            if (text.Length % 4 == 1)
                return null;
            foreach (char c in text)
                if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-'))
                    return null;
            string padded = text.Replace('-', '+').Replace('_', '/') + new string('=', (4 - text.Length % 4) % 4);
            byte[] data;
            try
            {
                data = Convert.FromBase64String(padded);
            }
            catch (FormatException)
            {
                return null;
            }
            return Base64UrlEncode(data) == text ? data : null;
        }
    }
}
