namespace Embody.Client
{
    // What a decoder returns: a value, or the stable DecodeError saying why the bytes were refused
    // (docs/protocol.md §7). Decoders never throw on network input: errors are values here.
    public struct Decoded<T> where T : class
    {
        public readonly T Value;
        public readonly DecodeError Error;

        private Decoded(T value, DecodeError error)
        {
            Value = value;
            Error = error;
        }

        public bool Ok => Error == DecodeError.None;

        // The error's stable name ("truncated", "bad_json", ...), or "none".
        public string ErrorName => WireText.Name(Error);

        public static Decoded<T> Success(T value) => new Decoded<T>(value, DecodeError.None);
        public static Decoded<T> Fail(DecodeError error) => new Decoded<T>(null, error);
    }
}
