using System;
using System.Net;
using System.Net.Sockets;
using System.Text;
using System.Threading.Tasks;
using NUnit.Framework;

namespace Embody.Client.Tests
{
    // The upgrade URL names the room (docs/protocol.md §1, "The room in the URL"): a room-affine
    // gateway routes the socket by it before the first message, so every attempt must carry it.
    [TestFixture]
    public class UpgradeUrlTests
    {
        private static string Url(string server, string room, string token = null) =>
            new ClientOptions { ServerUri = new Uri(server), Room = room, Token = token }.EndpointUri().AbsoluteUri;

        [Test]
        public void TheUpgradeUrlNamesTheRoomThenTheToken()
        {
            Assert.AreEqual("ws://h:1/v1/avatar?room=lobby", Url("ws://h:1", "lobby"));
            Assert.AreEqual("ws://h:1/v1/avatar?room=lobby", Url("ws://h:1/", "lobby"));
            Assert.AreEqual("ws://h:1/v1/avatar?room=r-2&token=a.b.1.s", Url("ws://h:1", "r-2", "a.b.1.s"));
            Assert.AreEqual("wss://h/embody/v1/avatar?room=lobby", Url("wss://h/embody/v1/avatar", "lobby"));
        }

        [Test]
        public void TheUpgradeUrlEscapesItsValuesAndKeepsAKeyTheServerUriAlreadyHas()
        {
            // Neither value is valid (the server refuses both), but the URL must still say what
            // the caller set, not a different room.
            Assert.AreEqual("ws://h:1/v1/avatar?room=a%26b&token=x%2By%3D", Url("ws://h:1", "a&b", "x+y="));
            Assert.AreEqual("ws://h:1/v1/avatar?room=attic&token=t", Url("ws://h:1/v1/avatar?room=attic", "lobby", "t"));
            Assert.AreEqual("ws://h:1/v1/avatar?token=t&room=lobby", Url("ws://h:1/v1/avatar?token=t", "lobby", "u"));
            Assert.AreEqual("ws://h:1/v1/avatar?token=t", Url("ws://h:1/v1/avatar?token=t", "", null));
        }

        [Test]
        public void TheClientUpgradesWithTheRoomInTheRequestLine()
        {
            var listener = new TcpListener(IPAddress.Loopback, 0);
            listener.Start();
            int port = ((IPEndPoint)listener.LocalEndpoint).Port;
            var options = new ClientOptions
            {
                ServerUri = new Uri("ws://127.0.0.1:" + port), Room = "attic", Token = "a.b.1.s",
            };
            try
            {
                using (var client = new EmbodyClient(options))
                {
                    client.Start();
                    Task<TcpClient> accepted = listener.AcceptTcpClientAsync();
                    Assert.IsTrue(accepted.Wait(TimeSpan.FromSeconds(5)), "the client did not connect within 5 s");
                    using (TcpClient socket = accepted.Result)
                    {
                        socket.ReceiveTimeout = 5000;
                        string request = ReadHead(socket.GetStream());
                        string line = request.Substring(0, request.IndexOf("\r\n", StringComparison.Ordinal));
                        Assert.AreEqual("GET /v1/avatar?room=attic&token=a.b.1.s HTTP/1.1", line);
                        StringAssert.Contains("Sec-WebSocket-Protocol: " + Wire.Subprotocol, request);
                    }
                }
            }
            finally
            {
                listener.Stop();
            }
        }

        // The HTTP request head, up to its blank line (at most 8 KiB).
        private static string ReadHead(NetworkStream stream)
        {
            var head = new StringBuilder();
            var one = new byte[1];
            while (head.Length < 8192 && !head.ToString().EndsWith("\r\n\r\n", StringComparison.Ordinal))
            {
                if (stream.Read(one, 0, 1) != 1)
                    break;
                head.Append((char)one[0]);
            }
            return head.ToString();
        }
    }
}
