using System;
using System.Collections.Concurrent;
using System.Diagnostics;
using System.Globalization;
using System.Threading;
using Embody.Client;

// When the client reconnects and when it must not (docs/protocol.md §8), against real servers.
internal static class ReconnectCases
{
    // The servers of this case run the rule gait: the default (match) gait builds its database at
    // start-up, 1–3 s on this 2-core machine under load, and that is the server's start-up, not
    // the client's reconnect, which is what this case measures.
    private const string ServerArgs = "--gait rules";

    // The server stays away this long after SIGTERM before it starts again, longer than the
    // backoff's first wait (0.5 s ± 25 %), so the client meets a refused connection and backs off.
    private const double DownSeconds = 1.0;

    // SIGTERM to the restarted server's echo: the backoff's second retry comes 0.5 s + 1 s, each
    // ± 25 %, after the close (1.125–1.875 s), the server being back after DownSeconds; then the
    // handshake, join and a frame. Measured: clients/csharp/README.md.
    private const double MaxBackSeconds = 3;

    private const string DrainReason = "server draining: reconnect and rejoin";

    // Submits the standing pose at 60 Hz from its own thread until disposed, as an app's frame loop
    // would, through connects, drains and reconnects alike.
    private sealed class PosePump : IDisposable
    {
        private readonly EmbodyClient client_;
        private readonly Thread thread_;
        private volatile bool running_ = true;
        private long lastSeq_;

        public PosePump(EmbodyClient client)
        {
            client_ = client;
            thread_ = new Thread(Run) { IsBackground = true, Name = "pose pump" };
            thread_.Start();
        }

        public uint LastSeq => (uint)Interlocked.Read(ref lastSeq_);

        private void Run()
        {
            var clock = Stopwatch.StartNew();
            DevicePose hmd = UnityConventions.Device(new DevicePose(new Vec3(0f, 1.62f, 0f), Quat.Identity));
            DevicePose left = UnityConventions.Device(new DevicePose(new Vec3(-0.22f, 0.95f, 0.12f), Quat.Identity));
            DevicePose right = UnityConventions.Device(new DevicePose(new Vec3(0.22f, 0.95f, 0.12f), Quat.Identity));
            while (running_)
            {
                Interlocked.Exchange(ref lastSeq_, client_.SubmitPose(clock.Elapsed.TotalSeconds, hmd, left, right));
                Thread.Sleep(TimeSpan.FromSeconds(1 / 60.0));
            }
        }

        public void Dispose()
        {
            running_ = false;
            thread_.Join();
        }
    }

    private struct Close
    {
        public int? Code;
        public string Reason;
        public bool Again;
        public double AtS;  // on the case's clock
    }

    // Joined the room again, and a frame carries this avatar with a seq sent at or after `sinceSeq`.
    private static bool EchoedSince(EmbodyClient client, string room, uint sinceSeq)
    {
        if (client.State != ClientState.Joined || client.Welcome == null || client.Welcome.Room != room)
            return false;
        Frame f;
        client.TryGetLatestFrame(out f);
        AvatarState own = f?.Find(client.AvatarId);
        return own != null && own.LastSeq >= sinceSeq;
    }

    // A server stopped with SIGTERM closes with 1001 and the drain reason; the client waits out its
    // backoff, reconnects to the server started again on the same port, rejoins the same room and
    // its avatar is echoed again. Returns the seconds from SIGTERM to that echo (NaN on failure).
    public static double DrainedServerComesBack(string serverBin, string workDir)
    {
        const string room = "csharp-reconnect";
        ServerProcess server = ServerProcess.Start(serverBin, workDir, 0, ServerArgs);
        int port = server.Port;
        var closes = new ConcurrentQueue<Close>();
        var clock = new Stopwatch();
        var options = new ClientOptions
        {
            ServerUri = new Uri("ws://127.0.0.1:" + port.ToString(CultureInfo.InvariantCulture)),
            Room = room,
            Name = "C# reconnect",
            Avatar = "mannequin",
        };
        double back = double.NaN;
        try
        {
            using (var client = new EmbodyClient(options))
            {
                client.Disconnected += (code, again) => closes.Enqueue(new Close
                {
                    Code = code, Reason = client.LastCloseReason, Again = again, AtS = clock.Elapsed.TotalSeconds,
                });
                client.Start();
                using (var pump = new PosePump(client))
                {
                    bool first = EndToEnd.WaitFor(() => EchoedSince(client, room, 1), 10);
                    EndToEnd.Check(first, string.Format("reconnect: joined {0} on server pid {1} (port {2}), own avatar {3} echoed",
                                                        room, server.Pid, port, client.AvatarId));
                    if (!first)
                        return back;

                    clock.Start();
                    server.Terminate();
                    Close drained = default(Close);
                    bool closed = EndToEnd.WaitFor(() => closes.TryPeek(out drained), 3);
                    EndToEnd.Check(closed && drained.Code == (int)CloseCode.GoingAway && drained.Reason == DrainReason && drained.Again,
                                   string.Format(CultureInfo.InvariantCulture,
                                                 "reconnect: SIGTERM, the client saw close {0} \"{1}\" after {2:F3} s and will reconnect: {3}",
                                                 drained.Code, drained.Reason, drained.AtS, drained.Again));
                    int? status = server.WaitForExit(TimeSpan.FromSeconds(5));
                    double downS = clock.Elapsed.TotalSeconds;
                    EndToEnd.Check(status == 0, string.Format(CultureInfo.InvariantCulture,
                                                              "reconnect: the drained server exited with {0} after {1:F3} s", status, downS));
                    server.Dispose();

                    while (clock.Elapsed.TotalSeconds < DownSeconds)
                        Thread.Sleep(5);
                    server = ServerProcess.Start(serverBin, workDir, port, ServerArgs);
                    double upS = clock.Elapsed.TotalSeconds;
                    uint sinceSeq = pump.LastSeq;
                    bool echoed = EndToEnd.WaitFor(() => EchoedSince(client, room, sinceSeq), 15);
                    double backS = clock.Elapsed.TotalSeconds;
                    int refused = 0;
                    foreach (Close c in closes)
                        refused += c.Code.HasValue ? 0 : 1;
                    EndToEnd.Check(echoed && backS <= MaxBackSeconds && refused >= 1, string.Format(CultureInfo.InvariantCulture,
                        "reconnect: server started again on port {0} (pid {1}) {2:F3} s after SIGTERM; the client rejoined {3} as avatar {4} " +
                        "and its avatar was echoed (last_seq ≥ {5}) {6:F3} s after SIGTERM, {7:F3} s after the restart, " +
                        "{8} refused attempt(s) meanwhile (at most {9:F0} s)",
                        port, server.Pid, upS, client.Welcome?.Room, client.AvatarId, sinceSeq, backS, backS - upS, refused, MaxBackSeconds));
                    if (echoed)
                        back = backS;
                }
                int? left = client.LeaveAsync(TimeSpan.FromSeconds(5)).Result;
                EndToEnd.Check(left == (int)CloseCode.Left, "reconnect: left with " + left);
            }
        }
        finally
        {
            server.Dispose();
        }
        return back;
    }

    // A 40xx close means the client did something wrong: connecting again unchanged would fail the
    // same way, so the client stops. Here the URL's ?room= and the join's room differ (4008).
    public static void ClientErrorDoesNotReconnect(Uri serverUri)
    {
        var b = new UriBuilder(serverUri) { Path = Wire.EndpointPath, Query = Wire.RoomQueryKey + "=elsewhere" };
        var closes = new ConcurrentQueue<Close>();
        var options = new ClientOptions
        {
            ServerUri = b.Uri,
            Room = "csharp-e2e-mismatch",
            Name = "C# mismatch",
            // Fast retries, so that a wrong reconnect would show several attempts within the wait.
            Reconnect = new ReconnectPolicy { InitialDelay = TimeSpan.FromMilliseconds(50), MaxDelay = TimeSpan.FromMilliseconds(100) },
        };
        using (var client = new EmbodyClient(options))
        {
            client.Disconnected += (code, again) => closes.Enqueue(new Close { Code = code, Again = again });
            client.Start();
            bool stopped = EndToEnd.WaitFor(() => client.State == ClientState.Closed, 5);
            Thread.Sleep(1000);
            Close only = default(Close);
            closes.TryPeek(out only);
            ErrorCode? error = null;
            ServerMessage m;
            while (client.TryDequeueMessage(out m))
                if (m is ErrorMessage)
                    error = ((ErrorMessage)m).Code;
            EndToEnd.Check(stopped && closes.Count == 1 && only.Code == (int)CloseCode.RoomMismatch && !only.Again &&
                               error == ErrorCode.RoomMismatch && client.State == ClientState.Closed,
                           string.Format("no reconnect after 40xx: URL {0} with a join for {1}: error {2}, close {3} ({4}), " +
                                         "{5} connection(s) in 1 s with 50 ms backoff, state {6}",
                                         options.EndpointUri().PathAndQuery, options.Room,
                                         error.HasValue ? WireText.Name(error.Value) : "none", only.Code,
                                         WireText.CloseName(only.Code ?? 0), closes.Count, client.State));
        }
    }
}
