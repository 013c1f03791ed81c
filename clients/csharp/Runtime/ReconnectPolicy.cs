using System;

namespace Embody.Client
{
    // When and how soon EmbodyClient reconnects (docs/protocol.md §8): after a connection lost or
    // refused without any close code (the server restarting, the network dropping), and after a
    // close whose code the spec lets a client retry (Wire.CloseAllowsReconnect, generated
    // from proto/spec/wire.json like every client's rule): 1001 going away, 1011, 41xx overload,
    // 42xx server errors and 4902 idle timeout. Never after 1000, 40xx (the client did something
    // wrong; it would fail again unchanged), 4900 left, 4901 replaced or the other RFC 6455 codes.
    // The delay doubles per failed attempt from InitialDelay up to MaxDelay, with ±Jitter so a
    // restarted server is not hit by every client in the same instant; it starts over after a
    // session that reached welcome.
    public sealed class ReconnectPolicy
    {
        public TimeSpan InitialDelay = TimeSpan.FromSeconds(0.5);
        public TimeSpan MaxDelay = TimeSpan.FromSeconds(15);
        // Fraction of the delay added or taken at random, [0, 1).
        public double Jitter = 0.25;
        // Consecutive failed attempts before the client gives up (State becomes Closed).
        public int MaxAttempts = int.MaxValue;

        // closeCode null: the connection ended or failed without a close frame.
        public static bool ShouldReconnect(int? closeCode)
        {
            if (!closeCode.HasValue)
                return true;
            return Wire.CloseAllowsReconnect(closeCode.Value);
        }

        // The wait before attempt number `attempt` (0 for the first retry); unit01 in [0, 1) picks
        // the jitter (a random number in use, fixed in tests).
        public TimeSpan Delay(int attempt, double unit01)
        {
            double baseS = InitialDelay.TotalSeconds * Math.Pow(2, Math.Min(attempt, 30));
            baseS = Math.Min(baseS, MaxDelay.TotalSeconds);
            return TimeSpan.FromSeconds(baseS * (1 + Jitter * (2 * unit01 - 1)));
        }
    }
}
