// Byte and bit streams for the binary codecs, in the style of yojimbo's serialize (as
// proto/src/stream.h in C++): one serialize function per layout serves writing, reading and
// measuring. Every field call takes the value to write and returns the value of the field: a
// writer writes its argument and returns it, a reader ignores it and returns what it read, so a
// serialize function is `x = s.u8(x)` for each field in wire order and encode and decode cannot
// disagree about the layout. Little-endian; bits are packed least-significant first.
import type { DecodeError } from './wire';

export interface Stream {
  readonly reading: boolean;
  u8(v: number): number;
  u16(v: number): number;
  u32(v: number): number;
  i16(v: number): number;
  f32(v: number): number;
  f64(v: number): number;
  /** `count` <= 32 bits of an unsigned integer, lowest bit first. */
  bits(v: number, count: number): number;
  /** Pads to the next byte with zero bits (a reader refuses non-zero padding: out_of_range). */
  align(): void;
}

/** Writes into a buffer sized by a Measurer over the same serialize function. */
export class Writer implements Stream {
  readonly reading = false;
  private readonly view: DataView;
  private pos = 0;
  private acc = 0;
  private bit = 0;
  constructor(private readonly out: Uint8Array) {
    this.view = new DataView(out.buffer, out.byteOffset, out.byteLength);
  }
  get size(): number { return this.pos; }
  private at(n: number): number {
    if (this.pos + n > this.out.length) throw new RangeError('buffer too small');
    const p = this.pos;
    this.pos += n;
    return p;
  }
  u8(v: number): number { this.view.setUint8(this.at(1), v); return v; }
  u16(v: number): number { this.view.setUint16(this.at(2), v, true); return v; }
  u32(v: number): number { this.view.setUint32(this.at(4), v, true); return v; }
  i16(v: number): number { this.view.setInt16(this.at(2), v, true); return v; }
  f32(v: number): number { this.view.setFloat32(this.at(4), v, true); return v; }
  f64(v: number): number { this.view.setFloat64(this.at(8), v, true); return v; }
  bits(v: number, count: number): number {
    for (let got = 0; got < count;) {
      const n = Math.min(count - got, 8 - this.bit);
      this.acc |= (Math.floor(v / 2 ** got) & ((1 << n) - 1)) << this.bit;
      got += n;
      this.bit += n;
      if (this.bit === 8) this.flush();
    }
    return v;
  }
  align(): void { if (this.bit !== 0) this.flush(); }
  private flush(): void {
    this.out[this.at(1)] = this.acc;
    this.acc = 0;
    this.bit = 0;
  }
}

/** Counts the bytes a Writer would write. */
export class Measurer implements Stream {
  readonly reading = false;
  private bitCount = 0;
  get size(): number { return Math.ceil(this.bitCount / 8); }
  u8(v: number): number { this.bitCount += 8; return v; }
  u16(v: number): number { this.bitCount += 16; return v; }
  u32(v: number): number { this.bitCount += 32; return v; }
  i16(v: number): number { this.bitCount += 16; return v; }
  f32(v: number): number { this.bitCount += 32; return v; }
  f64(v: number): number { this.bitCount += 64; return v; }
  bits(v: number, count: number): number { this.bitCount += count; return v; }
  align(): void { this.bitCount = Math.ceil(this.bitCount / 8) * 8; }
}

/** Reads without ever reading past the end: the first error is kept and later reads return 0. */
export class Reader implements Stream {
  readonly reading = true;
  private readonly view: DataView;
  private pos: number;
  private current = 0;
  private bit = 0;
  error: DecodeError | null = null;
  constructor(private readonly bytes: Uint8Array, offset = 0) {
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.pos = offset;
  }
  get remaining(): number { return this.bytes.length - this.pos; }
  fail(error: DecodeError): void { this.error ??= error; }
  /** The offset of an n-byte field, or -1 (and truncated) when it is not all there. */
  private at(n: number): number {
    if (this.error !== null) return -1;
    if (this.pos + n > this.bytes.length) {
      this.fail('truncated');
      return -1;
    }
    const p = this.pos;
    this.pos += n;
    return p;
  }
  u8(_v: number): number { const p = this.at(1); return p < 0 ? 0 : this.view.getUint8(p); }
  u16(_v: number): number { const p = this.at(2); return p < 0 ? 0 : this.view.getUint16(p, true); }
  u32(_v: number): number { const p = this.at(4); return p < 0 ? 0 : this.view.getUint32(p, true); }
  i16(_v: number): number { const p = this.at(2); return p < 0 ? 0 : this.view.getInt16(p, true); }
  f32(_v: number): number { const p = this.at(4); return p < 0 ? 0 : this.view.getFloat32(p, true); }
  f64(_v: number): number { const p = this.at(8); return p < 0 ? 0 : this.view.getFloat64(p, true); }
  bits(_v: number, count: number): number {
    let value = 0;
    for (let got = 0; got < count;) {
      if (this.bit === 0) this.current = this.u8(0);
      const n = Math.min(count - got, 8 - this.bit);
      value += ((this.current >> this.bit) & ((1 << n) - 1)) * 2 ** got;
      got += n;
      this.bit = (this.bit + n) & 7;
    }
    return value;
  }
  align(): void {
    if (this.bit === 0) return;
    if (this.current >> this.bit !== 0) this.fail('out_of_range');
    this.bit = 0;
  }
}
