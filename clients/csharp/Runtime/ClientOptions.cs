using System;
using System.Text;

namespace Embody.Client
{
    // What EmbodyClient needs to join. Only ServerUri, Room and Name have no usable default.
    public sealed class ClientOptions
    {
        // ws://host:port or wss://host:port; the endpoint path (Wire.EndpointPath) is added when
        // the URI has none.
        public Uri ServerUri;
        // Identifier: 1–64 of [A-Za-z0-9_-]. Named in the join and in the upgrade URL's ?room=.
        public string Room = "lobby";
        // Display name, 1–64 UTF-8 bytes.
        public string Name = "unity";
        public BodyProfile Profile = new BodyProfile();
        // The avatar model the others should draw (JoinMessage.Avatar: a URL or a model's name,
        // display only); null for none.
        public string Avatar;
        // Join token when the server requires one (sent in the handshake's ?token= query, so a bad
        // one is refused before the upgrade).
        public string Token;
        public TimeSpan ConnectTimeout = TimeSpan.FromSeconds(10);
        public ReconnectPolicy Reconnect = new ReconnectPolicy();
        // Control messages (calibrate, ping, leave) waiting to be sent; beyond it Calibrate and
        // Ping return false instead of growing the queue.
        public int MaxQueuedControlMessages = 16;
        // Server messages kept for TryDequeueMessage; the oldest is dropped beyond it.
        public int MaxQueuedServerMessages = 256;

        // The URL the client upgrades (every attempt, reconnects too): ServerUri with
        // Wire.EndpointPath when it has no path, then ?room=Room (so a room-affine gateway routes
        // the upgrade before the first message, docs/protocol.md §1), then &token=Token, each
        // value percent-escaped. A key ServerUri's query already holds is kept as it is.
        public Uri EndpointUri()
        {
            var b = new UriBuilder(ServerUri);
            if (b.Path == "" || b.Path == "/")
                b.Path = Wire.EndpointPath;
            // UriBuilder.Query reads with its '?' and, on .NET Framework and Mono, adds one when set.
            var query = new StringBuilder(b.Query.TrimStart('?'));
            if (!string.IsNullOrEmpty(Room))
                AddParameter(query, Wire.RoomQueryKey, Room);
            if (!string.IsNullOrEmpty(Token))
                AddParameter(query, TokenQueryKey, Token);
            b.Query = query.ToString();
            return b.Uri;
        }

        private const string TokenQueryKey = "token";

        private static void AddParameter(StringBuilder query, string key, string value)
        {
            foreach (string pair in query.ToString().Split('&'))
            {
                int equals = pair.IndexOf('=');
                if ((equals < 0 ? pair : pair.Substring(0, equals)) == key)
                    return;
            }
            if (query.Length > 0 && query[query.Length - 1] != '&')
                query.Append('&');
            query.Append(key).Append('=').Append(Uri.EscapeDataString(value));
        }
    }
}
