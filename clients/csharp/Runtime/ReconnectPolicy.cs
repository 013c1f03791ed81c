using System;

namespace Embody.Client
{
    // When and how soon EmbodyClient reconnects (docs/protocol.md §8): after a close with 1001
    // (server going away), 41xx (overload) or 42xx (server error), and after a connection lost or
    // refused without any close code (the server restarting, the network dropping). Never after
    // 1000, 40xx (the client did something wrong; it would fail again unchanged), 49xx (left,
    // replaced, idle) or the other RFC 6455 codes. The delay doubles per failed attempt from
    // InitialDelay up to MaxDelay, with ±Jitter so a restarted server is not hit by every client
    // in the same instant; it starts over after a session that reached welcome.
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
            int c = closeCode.Value;
            return c == (int)CloseCode.GoingAway || (c >= 4100 && c <= 4199) || (c >= 4200 && c <= 4299);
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
