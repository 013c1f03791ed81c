using System;
using System.Collections.Concurrent;
using System.Collections.Generic;
using System.Net.WebSockets;
using System.Text;
using System.Threading;
using System.Threading.Tasks;

namespace Embody.Client
{
    public enum ClientState
    {
        // Not started, or waiting for the handshake / welcome.
        Connecting,
        // Welcome received: poses are streamed, frames arrive.
        Joined,
        // The connection ended with a retryable code; waiting out the backoff.
        Reconnecting,
        // Finished: left, disposed, refused with a non-retryable code, or out of attempts.
        Closed,
    }

    // A connection to embody-server (docs/protocol.md): opens the WebSocket with the embody.v1
    // subprotocol, joins, streams poses and hands decoded frames and control messages to the
    // caller, and reconnects with backoff as ReconnectPolicy says.
    //
    // Threads: every public method may be called from any thread and returns at once. SubmitPose
    // writes a latest-pose slot and wakes one send loop (a pose not yet sent is replaced: the server
    // keeps only the latest per tick anyway), so the caller's frame loop never waits on the network.
    // FrameReceived, MessageReceived and Disconnected are raised on the network thread; in Unity or
    // Godot, poll TryGetLatestFrame / TryDequeueMessage from the main thread instead.
    public sealed class EmbodyClient : IDisposable
    {
        private readonly ClientOptions options_;
        private readonly CancellationTokenSource stop_ = new CancellationTokenSource();
        private readonly SemaphoreSlim wake_ = new SemaphoreSlim(0, 1);
        private readonly ConcurrentQueue<ClientMessage> control_ = new ConcurrentQueue<ClientMessage>();
        private readonly ConcurrentQueue<ServerMessage> received_ = new ConcurrentQueue<ServerMessage>();
        private readonly Dictionary<ushort, AvatarInfo> roster_ = new Dictionary<ushort, AvatarInfo>();
        private readonly Random jitter_ = new Random();
        private PoseMessage latestPose_;
        private Frame latestFrame_;
        private int woken_;
        private int newFrame_;
        private long seq_;
        private volatile bool leaving_;
        private Task run_;
        private TaskCompletionSource<int?> left_ = new TaskCompletionSource<int?>();

        public EmbodyClient(ClientOptions options)
        {
            if (options == null || options.ServerUri == null)
                throw new ArgumentException("ClientOptions.ServerUri is required", nameof(options));
            options_ = options;
        }

        public ClientState State { get; private set; } = ClientState.Connecting;
        // Yours, from the latest welcome; 0 before the first.
        public ushort AvatarId { get; private set; }
        public WelcomeMessage Welcome { get; private set; }
        // The code of the latest close (null: the connection failed or dropped without one).
        public int? LastCloseCode { get; private set; }
        public string LastCloseReason { get; private set; }
        // Frames and messages that did not decode (counted and dropped, never thrown).
        public int DecodeFailures => decodeFailures_;
        private int decodeFailures_;

        public event Action<Frame> FrameReceived;
        public event Action<ServerMessage> MessageReceived;
        // After each connection ends: the close code (null when none) and whether it reconnects.
        public event Action<int?, bool> Disconnected;

        // Starts connecting in the background.
        public void Start()
        {
            if (run_ == null)
                run_ = Task.Run(RunAsync);
        }

        // Queues a pose for the next send and returns its seq. Devices passed as null are sent as
        // lost (validity bit clear). Never blocks; a pose not yet sent is replaced by this one.
        public uint SubmitPose(double clientTimeS, DevicePose? hmd, DevicePose? left, DevicePose? right)
        {
            var pose = new PoseMessage { Seq = (uint)Interlocked.Increment(ref seq_), ClientTimeS = clientTimeS };
            if (hmd.HasValue)
                pose.Set(Device.Hmd, hmd.Value);
            if (left.HasValue)
                pose.Set(Device.Left, left.Value);
            if (right.HasValue)
                pose.Set(Device.Right, right.Value);
            Interlocked.Exchange(ref latestPose_, pose);
            Wake();
            return pose.Seq;
        }

        // Queues a calibrate (sent after any queued control message); false when the queue is full.
        public bool Calibrate(CalibrateMessage message) => Enqueue(message);

        public bool Ping(double clientTimeS) => Enqueue(new PingMessage { ClientTimeS = clientTimeS });

        // Sends leave and waits for the server's close (4900), at most `timeout`. Returns the close
        // code (null when the connection ended without one or timed out).
        public async Task<int?> LeaveAsync(TimeSpan timeout)
        {
            leaving_ = true;
            control_.Enqueue(new LeaveMessage());
            Wake();
            Task done = await Task.WhenAny(left_.Task, Task.Delay(timeout)).ConfigureAwait(false);
            int? code = done == left_.Task ? left_.Task.Result : null;
            stop_.Cancel();
            return code;
        }

        // The newest frame, and whether it arrived since the previous call returned true.
        public bool TryGetLatestFrame(out Frame frame)
        {
            frame = Volatile.Read(ref latestFrame_);
            return frame != null && Interlocked.Exchange(ref newFrame_, 0) == 1;
        }

        public bool TryDequeueMessage(out ServerMessage message) => received_.TryDequeue(out message);

        // The avatar's skeleton and profile as the server last described it (welcome, joined,
        // updated), or false when it is not in the room.
        public bool TryGetAvatar(ushort id, out AvatarInfo avatar)
        {
            lock (roster_)
                return roster_.TryGetValue(id, out avatar);
        }

        public void Dispose()
        {
            stop_.Cancel();
        }

        // ---- Internals ---------------------------------------------------------------------------

        private bool Enqueue(ClientMessage m)
        {
            if (control_.Count >= options_.MaxQueuedControlMessages)
                return false;
            control_.Enqueue(m);
            Wake();
            return true;
        }

        private void Wake()
        {
            if (Interlocked.Exchange(ref woken_, 1) == 0)
                wake_.Release();
        }

        private async Task RunAsync()
        {
            int attempt = 0;
            CancellationToken ct = stop_.Token;
            while (!ct.IsCancellationRequested)
            {
                State = ClientState.Connecting;
                bool welcomed = await SessionAsync(ct).ConfigureAwait(false);
                if (welcomed)
                    attempt = 0;
                bool again = !leaving_ && !ct.IsCancellationRequested && ReconnectPolicy.ShouldReconnect(LastCloseCode) &&
                             attempt < options_.Reconnect.MaxAttempts;
                Disconnected?.Invoke(LastCloseCode, again);
                if (!again)
                    break;
                State = ClientState.Reconnecting;
                double unit;
                lock (jitter_)
                    unit = jitter_.NextDouble();
                try
                {
                    await Task.Delay(options_.Reconnect.Delay(attempt++, unit), ct).ConfigureAwait(false);
                }
                catch (OperationCanceledException)
                {
                    break;
                }
            }
            State = ClientState.Closed;
            left_.TrySetResult(LastCloseCode);
        }

        // One connection, from handshake to close. True when it reached welcome.
        private async Task<bool> SessionAsync(CancellationToken ct)
        {
            LastCloseCode = null;
            LastCloseReason = null;
            bool welcomed = false;
            using (var ws = new ClientWebSocket())
            using (var session = CancellationTokenSource.CreateLinkedTokenSource(ct))
            {
                Task sending = null;
                try
                {
                    ws.Options.AddSubProtocol(Wire.Subprotocol);
                    using (var connectTimeout = CancellationTokenSource.CreateLinkedTokenSource(ct))
                    {
                        connectTimeout.CancelAfter(options_.ConnectTimeout);
                        await ws.ConnectAsync(options_.EndpointUri(), connectTimeout.Token).ConfigureAwait(false);
                    }
                    if (ws.SubProtocol != Wire.Subprotocol)
                    {
                        // A server that does not speak embody.v1: retrying will not change that.
                        LastCloseCode = (int)CloseCode.ProtocolError;
                        LastCloseReason = "server did not select " + Wire.Subprotocol;
                        await ws.CloseOutputAsync(WebSocketCloseStatus.ProtocolError, "", ct).ConfigureAwait(false);
                        return false;
                    }
                    var join = new JoinMessage
                    {
                        Room = options_.Room, Name = options_.Name, Profile = options_.Profile,
                        Avatar = options_.Avatar,
                    };
                    await SendTextAsync(ws, join, ct).ConfigureAwait(false);
                    sending = SendLoopAsync(ws, session.Token);
                    welcomed = await ReceiveLoopAsync(ws, ct).ConfigureAwait(false);
                }
                catch (OperationCanceledException)
                {
                }
                catch (Exception e)
                {
                    // Refused, reset or dropped (WebSocketException, IOException, ...): reported
                    // through LastCloseReason; without a close code the policy retries.
                    LastCloseReason = e.Message;
                }
                // The send loop stops with the connection, however it ended, so that it never takes
                // a wake-up or a queued message meant for the next connection.
                session.Cancel();
                if (sending != null)
                {
                    try
                    {
                        await sending.ConfigureAwait(false);
                    }
                    catch (Exception)
                    {
                        // Cancelled, or a send the close cut short (InvalidOperationException once
                        // the socket left Open): the connection is over either way, and its close
                        // code and reason, already read, are what the caller sees.
                    }
                }
                // Only now that nothing else sends (a WebSocket allows one send at a time).
                await SendCloseAsync(ws).ConfigureAwait(false);
                if (ws.CloseStatus.HasValue && !LastCloseCode.HasValue)
                {
                    LastCloseCode = (int)ws.CloseStatus.Value;
                    LastCloseReason = ws.CloseStatusDescription;
                }
            }
            AvatarId = welcomed ? AvatarId : (ushort)0;
            return welcomed;
        }

        // Answers the server's close, or closes a connection whose message was too big.
        private async Task SendCloseAsync(ClientWebSocket ws)
        {
            WebSocketCloseStatus? status = null;
            if (ws.State == WebSocketState.CloseReceived)
                status = WebSocketCloseStatus.NormalClosure;
            else if (ws.State == WebSocketState.Open && LastCloseCode == (int)CloseCode.MessageTooBig)
                status = WebSocketCloseStatus.MessageTooBig;
            if (!status.HasValue)
                return;
            try
            {
                using (var timeout = new CancellationTokenSource(options_.ConnectTimeout))
                    await ws.CloseOutputAsync(status.Value, "", timeout.Token).ConfigureAwait(false);
            }
            catch (Exception)
            {
                // The peer is gone already: nothing left to tell it.
            }
        }

        private static Task SendTextAsync(ClientWebSocket ws, ClientMessage m, CancellationToken ct)
        {
            EncodeError error;
            string text = TextCodec.Encode(m, out error);
            if (text == null)
                throw new ArgumentException("message has a NaN or infinite number: " + WireText.Name(error));
            byte[] bytes = Encoding.UTF8.GetBytes(text);
            return ws.SendAsync(new ArraySegment<byte>(bytes), WebSocketMessageType.Text, true, ct);
        }

        // The only sender once joined (a WebSocket allows one send at a time): queued control
        // messages first, then the latest pose, then sleep until SubmitPose or Enqueue wakes it.
        private async Task SendLoopAsync(ClientWebSocket ws, CancellationToken ct)
        {
            var buffer = new byte[Wire.PoseBinaryBytes];
            while (!ct.IsCancellationRequested)
            {
                await wake_.WaitAsync(ct).ConfigureAwait(false);
                Interlocked.Exchange(ref woken_, 0);
                ClientMessage m;
                while (control_.TryDequeue(out m))
                    await SendTextAsync(ws, m, ct).ConfigureAwait(false);
                if (State != ClientState.Joined)
                    continue;  // poses before welcome are refused (not_joined); keep the latest
                PoseMessage pose = Interlocked.Exchange(ref latestPose_, null);
                if (pose == null || BinaryCodec.EncodePose(pose, buffer) != EncodeError.None)
                    continue;  // an invalid pose (NaN, beyond ±32 m) is dropped here, not sent
                await ws.SendAsync(new ArraySegment<byte>(buffer), WebSocketMessageType.Binary, true, ct)
                    .ConfigureAwait(false);
            }
        }

        // Reads until the connection closes; true when a welcome arrived.
        private async Task<bool> ReceiveLoopAsync(ClientWebSocket ws, CancellationToken ct)
        {
            // One byte beyond the limit so an oversized message is seen as such.
            var buffer = new byte[Wire.MaxServerMessageBytes + 1];
            bool welcomed = false;
            while (ws.State == WebSocketState.Open || ws.State == WebSocketState.CloseSent)
            {
                int count = 0;
                WebSocketReceiveResult r;
                do
                {
                    r = await ws.ReceiveAsync(new ArraySegment<byte>(buffer, count, buffer.Length - count), ct)
                        .ConfigureAwait(false);
                    count += r.Count;
                } while (!r.EndOfMessage && r.MessageType != WebSocketMessageType.Close && count < buffer.Length);
                // Both closes are answered by SendCloseAsync once the send loop has stopped.
                if (r.MessageType == WebSocketMessageType.Close)
                {
                    LastCloseCode = r.CloseStatus.HasValue ? (int?)r.CloseStatus.Value : null;
                    LastCloseReason = r.CloseStatusDescription;
                    break;
                }
                if (!r.EndOfMessage)
                {
                    LastCloseCode = (int)CloseCode.MessageTooBig;
                    break;
                }
                if (r.MessageType == WebSocketMessageType.Binary)
                    OnFrame(buffer, count);
                else
                    welcomed |= OnText(buffer, count);
            }
            return welcomed;
        }

        private void OnFrame(byte[] data, int count)
        {
            Decoded<Frame> d = BinaryCodec.DecodeFrame(data, count);
            if (!d.Ok)
            {
                Interlocked.Increment(ref decodeFailures_);
                return;
            }
            Volatile.Write(ref latestFrame_, d.Value);
            Interlocked.Exchange(ref newFrame_, 1);
            FrameReceived?.Invoke(d.Value);
        }

        // True for a welcome.
        private bool OnText(byte[] data, int count)
        {
            Decoded<ServerMessage> d = TextCodec.DecodeServer(data, count);
            if (!d.Ok)
            {
                Interlocked.Increment(ref decodeFailures_);
                return false;
            }
            ServerMessage m = d.Value;
            bool welcome = false;
            lock (roster_)
            {
                var w = m as WelcomeMessage;
                if (w != null)
                {
                    roster_.Clear();
                    foreach (var a in w.Avatars)
                        roster_[a.Id] = a;
                    Welcome = w;
                    AvatarId = w.AvatarId;
                    welcome = true;
                }
                var joined = m as AvatarJoinedMessage;
                if (joined != null)
                    roster_[joined.Avatar.Id] = joined.Avatar;
                var updated = m as AvatarUpdatedMessage;
                if (updated != null)
                    roster_[updated.Avatar.Id] = updated.Avatar;
                var gone = m as AvatarLeftMessage;
                if (gone != null)
                    roster_.Remove(gone.Id);
            }
            if (welcome)
            {
                State = ClientState.Joined;
                Wake();  // a pose submitted before the welcome goes out now
            }
            while (received_.Count >= options_.MaxQueuedServerMessages)
            {
                ServerMessage dropped;
                received_.TryDequeue(out dropped);
            }
            received_.Enqueue(m);
            MessageReceived?.Invoke(m);
            return welcome;
        }
    }
}
