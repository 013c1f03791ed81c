using System;

namespace Embody.Client
{
    // What EmbodyClient needs to join. Only ServerUri, Room and Name have no usable default.
    public sealed class ClientOptions
    {
        // ws://host:port or wss://host:port; the endpoint path (Wire.EndpointPath) is added when
        // the URI has none.
        public Uri ServerUri;
        // Identifier: 1–64 of [A-Za-z0-9_-].
        public string Room = "lobby";
        // Display name, 1–64 UTF-8 bytes.
        public string Name = "unity";
        public BodyProfile Profile = new BodyProfile();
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

        internal Uri EndpointUri()
        {
            var b = new UriBuilder(ServerUri);
            if (b.Path == "" || b.Path == "/")
                b.Path = Wire.EndpointPath;
            if (Token != null)
                b.Query = "token=" + Uri.EscapeDataString(Token);
            return b.Uri;
        }
    }
}
