using System;
using System.Diagnostics;
using System.Globalization;
using System.IO;
using System.Threading;
using Mono.Unix.Native;

// An embody-server child of the end-to-end program, on 127.0.0.1, for the cases that stop and
// start a server themselves. Its pid is written to WORK_DIR/e2e-server.pid while it runs, so
// scripts/csharp stops it even when this program is killed by its timeout.
internal sealed class ServerProcess : IDisposable
{
    private static int starts_;
    private readonly Process process_;
    private readonly string pidFile_;

    public int Port { get; }
    public int Pid => process_.Id;

    private ServerProcess(Process process, string pidFile, int port)
    {
        process_ = process;
        pidFile_ = pidFile;
        Port = port;
    }

    // Starts the server and returns once it listens (its --port-file is written), or throws after
    // 10 s. port 0: an ephemeral port. extraArgs: more flags, e.g. "--gait rules".
    public static ServerProcess Start(string serverBin, string workDir, int port, string extraArgs = "")
    {
        string portFile = Path.Combine(workDir, "e2e-port-" + Interlocked.Increment(ref starts_));
        var info = new ProcessStartInfo(serverBin, string.Format(CultureInfo.InvariantCulture,
                       "--listen 127.0.0.1 --port {0} --port-file {1} --log-level warn {2}", port, portFile, extraArgs))
        {
            UseShellExecute = false,
        };
        Process process = Process.Start(info);
        string pidFile = Path.Combine(workDir, "e2e-server.pid");
        File.WriteAllText(pidFile, process.Id.ToString(CultureInfo.InvariantCulture));
        var clock = Stopwatch.StartNew();
        while (clock.Elapsed.TotalSeconds < 10)
        {
            int bound;
            if (File.Exists(portFile) && int.TryParse(File.ReadAllText(portFile).Trim(), NumberStyles.None,
                                                      CultureInfo.InvariantCulture, out bound))
                return new ServerProcess(process, pidFile, bound);
            if (process.HasExited)
                throw new InvalidOperationException("embody-server exited during start-up with " + process.ExitCode);
            Thread.Sleep(10);
        }
        process.Kill();
        throw new TimeoutException("embody-server wrote no port within 10 s");
    }

    // SIGTERM: the server stops accepting, closes every session with 1001 and exits.
    public void Terminate()
    {
        if (Syscall.kill(process_.Id, Signum.SIGTERM) != 0)
            throw new InvalidOperationException("kill(SIGTERM) failed: " + Stdlib.GetLastError());
    }

    // The exit status once it exited within `timeout`, else null.
    public int? WaitForExit(TimeSpan timeout)
    {
        if (!process_.WaitForExit((int)timeout.TotalMilliseconds))
            return null;
        File.Delete(pidFile_);
        return process_.ExitCode;
    }

    public void Dispose()
    {
        if (!process_.HasExited)
        {
            Terminate();
            if (WaitForExit(TimeSpan.FromSeconds(5)) == null)
                process_.Kill();
        }
        process_.WaitForExit();
        File.Delete(pidFile_);
        process_.Dispose();
    }
}
