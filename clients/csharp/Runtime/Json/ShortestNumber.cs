using System;
using System.Globalization;
using System.Text;

namespace Embody.Client.Json
{
    // Numbers as the protocol's canonical JSON writes them: the shortest digits that read back to
    // the same float (for f32 fields) or double (for f64 fields), laid out as C++'s std::to_chars
    // without a format does (the C++ encoder writes the golden vectors): fixed or scientific,
    // whichever is shorter, fixed on a tie; scientific as printf's %e ("1e-05"); never "-0".
    public static class ShortestNumber
    {
        public static string Format(double v) => Layout(v, ShortestDigits(v, 17, false));

        public static string Format(float v) => Layout(v, ShortestDigits(v, 9, true));

        // "d.ddddE+xxx" with the fewest digits that round-trip. Formatting the (exact) double with
        // an explicit precision is correctly rounded in Mono and .NET; "R" is not shortest there.
        private static string ShortestDigits(double v, int maxDigits, bool asFloat)
        {
            string s = null;
            for (int p = 1; p <= maxDigits; ++p)
            {
                s = v.ToString("E" + (p - 1), CultureInfo.InvariantCulture);
                double back = double.Parse(s, NumberStyles.Float, CultureInfo.InvariantCulture);
                if (asFloat ? (float)back == (float)v : back == v)
                    return s;
            }
            return s;
        }

        private static string Layout(double v, string scientific)
        {
            if (v == 0)
                return "0";  // also for −0: canonical JSON never writes "-0"
            // Split "-d.dddE+xxx" into sign, significant digits and the exponent of the first digit.
            bool negative = scientific[0] == '-';
            int e = scientific.IndexOf('E');
            string mantissa = scientific.Substring(negative ? 1 : 0, e - (negative ? 1 : 0));
            int exponent = int.Parse(scientific.Substring(e + 1), NumberStyles.AllowLeadingSign,
                                     CultureInfo.InvariantCulture);
            string digits = mantissa.Replace(".", "").TrimEnd('0');
            if (digits.Length == 0)
                digits = "0";

            var sci = new StringBuilder();
            sci.Append(digits[0]);
            if (digits.Length > 1)
                sci.Append('.').Append(digits, 1, digits.Length - 1);
            sci.Append('e').Append(exponent < 0 ? '-' : '+');
            int absExp = Math.Abs(exponent);
            if (absExp < 10)
                sci.Append('0');
            sci.Append(absExp.ToString(CultureInfo.InvariantCulture));

            var fixedForm = new StringBuilder();
            if (exponent >= 0)
            {
                if (digits.Length <= exponent + 1)
                {
                    fixedForm.Append(digits).Append('0', exponent + 1 - digits.Length);
                }
                else
                {
                    fixedForm.Append(digits, 0, exponent + 1).Append('.');
                    fixedForm.Append(digits, exponent + 1, digits.Length - exponent - 1);
                }
            }
            else
            {
                fixedForm.Append("0.").Append('0', -exponent - 1).Append(digits);
            }
            string chosen = fixedForm.Length <= sci.Length ? fixedForm.ToString() : sci.ToString();
            return negative ? "-" + chosen : chosen;
        }
    }
}
