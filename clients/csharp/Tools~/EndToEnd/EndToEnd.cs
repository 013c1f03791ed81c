using System;
using System.Diagnostics;
using System.Threading;
using Embody.Client;

// End-to-end check of the C# client against a real embody-server (scripts/csharp starts one on
// 127.0.0.1): join, 3 s of poses at 60 Hz built in Unity's space and converted as a Unity app
// would, the own avatar echoed with the last seq sent, and the composed body's eyes (head joint +
// R_head · eyes, in Unity's space) within a few centimetres of the HMD; then the reconnect rule
// (ReconnectCases): no reconnect after a 40xx close, and a server of its own stopped with SIGTERM
// and started again on the same port, rejoined within a measured bound. Prints one line per check;
// exit status 0 when all pass. Usage: EndToEnd.exe ws://127.0.0.1:PORT SERVER_BIN WORK_DIR
internal static class EndToEnd
{
    private const double PoseRateHz = 60;
    private const double StreamSeconds = 3;
    // "Within a few centimetres": the solver's head is placed from the HMD and the eye offset; the
    // frame's quantisation alone moves it by up to a few millimetres (docs/protocol.md §5).
    private const float MaxHeadErrorM = 0.03f;

    private static int failures_;

    internal static void Check(bool ok, string line)
    {
        Console.WriteLine("csharp e2e: {0} {1}", ok ? "ok  " : "FAIL", line);
        if (!ok)
            ++failures_;
    }

    internal static bool WaitFor(Func<bool> condition, double seconds)
    {
        var clock = Stopwatch.StartNew();
        while (!condition())
        {
            if (clock.Elapsed.TotalSeconds > seconds)
                return false;
            Thread.Sleep(5);
        }
        return true;
    }

    private static int Main(string[] args)
    {
        if (args.Length != 3)
        {
            Console.Error.WriteLine("usage: EndToEnd.exe ws://127.0.0.1:PORT SERVER_BIN WORK_DIR");
            return 2;
        }
        var serverUri = new Uri(args[0]);
        if (StreamAndCompose(serverUri))
        {
            ReconnectCases.ClientErrorDoesNotReconnect(serverUri);
            ReconnectCases.DrainedServerComesBack(args[1], args[2]);
        }
        Console.WriteLine("csharp e2e: {0}", failures_ == 0 ? "passed" : failures_ + " check(s) FAILED");
        return failures_ == 0 ? 0 : 1;
    }

    // Join, stream, the echo and the composed body; false when it could not join at all.
    private static bool StreamAndCompose(Uri serverUri)
    {
        var options = new ClientOptions
        {
            ServerUri = serverUri,
            Room = "csharp-e2e",
            Name = "C# e2e",
            Profile = new BodyProfile { Sex = Sex.Female, MassKg = 62.5f },
        };
        // The tracked points as a Unity app reads them (left-handed, +Z forward): standing at the
        // origin looking along +Z, controllers at the hips, a little forward.
        var hmdUnity = new DevicePose(new Vec3(0f, 1.62f, 0f), Quat.Identity);
        var leftUnity = new DevicePose(new Vec3(-0.22f, 0.95f, 0.12f), Quat.Identity);
        var rightUnity = new DevicePose(new Vec3(0.22f, 0.95f, 0.12f), Quat.Identity);

        using (var client = new EmbodyClient(options))
        {
            int frames = 0;
            client.FrameReceived += f => Interlocked.Increment(ref frames);
            client.Start();
            bool joined = WaitFor(() => client.State == ClientState.Joined, 10);
            Check(joined, string.Format("joined room {0} as avatar {1} (tick {2} Hz, {3} in the room)", options.Room,
                                        client.AvatarId, client.Welcome?.TickRateHz, client.Welcome?.Avatars.Count));
            if (!joined)
                return false;

            var clock = Stopwatch.StartNew();
            uint lastSeq = 0;
            int sent = 0;
            long submitTicks = 0;
            while (clock.Elapsed.TotalSeconds < StreamSeconds)
            {
                double t = clock.Elapsed.TotalSeconds;
                long before = Stopwatch.GetTimestamp();
                lastSeq = client.SubmitPose(t, UnityConventions.Device(hmdUnity), UnityConventions.Device(leftUnity),
                                            UnityConventions.Device(rightUnity));
                if (sent > 0)  // the first call includes JIT compilation
                    submitTicks = Math.Max(submitTicks, Stopwatch.GetTimestamp() - before);
                ++sent;
                double next = sent / PoseRateHz;
                double wait = next - clock.Elapsed.TotalSeconds;
                if (wait > 0)
                    Thread.Sleep(TimeSpan.FromSeconds(wait));
            }
            double submitUs = submitTicks * 1e6 / Stopwatch.Frequency;
            Check(sent >= 170, string.Format("sent {0} poses in {1:F1} s from the caller's thread; the slowest SubmitPose after the first took {2:F0} µs",
                                            sent, clock.Elapsed.TotalSeconds, submitUs));

            AvatarState own = null;
            bool echoed = WaitFor(() =>
            {
                Frame f;
                client.TryGetLatestFrame(out f);
                own = f?.Find(client.AvatarId);
                return own != null && own.LastSeq == lastSeq;
            }, 2);
            Check(echoed, string.Format("received {0} frames; own avatar {1} echoed last_seq {2} (last sent {3})", frames,
                                        client.AvatarId, own?.LastSeq, lastSeq));

            AvatarInfo info = null;
            bool calibrated = WaitFor(() => client.TryGetAvatar(client.AvatarId, out info) && info.Eyes.HasValue, 2);
            Check(calibrated, "the server sent the avatar's skeleton and eyes (" +
                              (info != null && info.Eyes.HasValue ? info.Eyes.Value.ToString() : "none") + " m)");
            if (own != null && calibrated)
            {
                var wire = new JointTransform[Wire.JointCount];
                var unity = new JointTransform[Wire.JointCount];
                BodyComposer.ComposeWorld(info, own, wire);
                UnityConventions.World(wire, unity);
                JointTransform head = unity[HumanoidBones.IndexOfVrm("head")];
                Vec3 eyesUnity = head.Position + head.Rotation.Rotate(UnityConventions.ModelVector(info.Eyes.Value));
                float error = Vec3.Distance(eyesUnity, hmdUnity.PositionWs);
                Check(error <= MaxHeadErrorM, string.Format(System.Globalization.CultureInfo.InvariantCulture,
                    "composed in Unity space, head + R_head·eyes = {0}, HMD = {1}: {2:F1} mm apart (at most {3:F0})",
                    eyesUnity, hmdUnity.PositionWs, error * 1000, MaxHeadErrorM * 1000));
                Vec3 forward = unity[0].Rotation.Rotate(new Vec3(0, 0, 1));
                Check(forward.Z > 0.9f, "the body faces the HMD's way, Unity +Z: hips forward " + forward);
                Vec3 leftHand = unity[HumanoidBones.IndexOfVrm("leftHand")].Position;
                Vec3 rightHand = unity[HumanoidBones.IndexOfVrm("rightHand")].Position;
                Check(leftHand.X < rightHand.X, string.Format("left hand {0} on the left (−X) of the right hand {1}", leftHand, rightHand));
            }

            int? code = client.LeaveAsync(TimeSpan.FromSeconds(5)).Result;
            Check(code == (int)CloseCode.Left && client.State == ClientState.Closed,
                  string.Format("left: the server closed with {0} ({1}), no reconnect", code, WireText.CloseName(code ?? 0)));
            Check(client.DecodeFailures == 0, client.DecodeFailures + " messages failed to decode");
        }
        return true;
    }
}
