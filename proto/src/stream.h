// Bit and byte streams for the binary codecs, in the style of yojimbo's serialize: one serialize
// function per message serves writing, reading and measuring. Little-endian; bits are packed
// least-significant first. Readers never read past the end: they record kTruncated and return 0.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "embody/proto/wire.h"

namespace embody::proto::detail {

class WriteStream {
 public:
  static constexpr bool kIsWriting = true;
  static constexpr bool kIsReading = false;

  explicit WriteStream(std::span<std::uint8_t> out) noexcept : out_(out) {}

  // Writes the low `count` bits of value (count <= 64). Whole bytes at a time through a 64-bit
  // accumulator: the bytes are those of writing bit by bit, at a tenth of the cost (a frame has
  // 22 rotations of 29 bits per avatar).
  void bits(std::uint64_t value, unsigned count) noexcept {
    while (count > 32) {  // keeps bit_ + count below 64 in the accumulator
      bits(value & 0xFFFFFFFFull, 32);
      value >>= 32;
      count -= 32;
    }
    const std::uint64_t mask = count == 0 ? 0 : (~std::uint64_t{0} >> (64 - count));
    std::uint64_t acc = accumulator_ | ((value & mask) << bit_);
    unsigned held = bit_ + count;
    while (held >= 8) {
      put(static_cast<std::uint8_t>(acc));
      acc >>= 8;
      held -= 8;
    }
    accumulator_ = static_cast<std::uint8_t>(acc);
    bit_ = held;
  }
  // Pads the bit stream with zero bits up to the next byte.
  void align() noexcept {
    if (bit_ != 0)
      flush_byte();
  }
  void u8(std::uint8_t v) noexcept { put(v); }
  void u16(std::uint16_t v) noexcept { put_le(v, 2); }
  void u32(std::uint32_t v) noexcept { put_le(v, 4); }
  void i16(std::int16_t v) noexcept { put_le(static_cast<std::uint16_t>(v), 2); }
  void f32(float v) noexcept { put_le(std::bit_cast<std::uint32_t>(v), 4); }
  void f64(double v) noexcept { put_le(std::bit_cast<std::uint64_t>(v), 8); }

  std::size_t size() const noexcept { return size_; }
  bool overflowed() const noexcept { return overflow_; }

 private:
  void flush_byte() noexcept {
    put(accumulator_);
    accumulator_ = 0;
    bit_ = 0;
  }
  void put(std::uint8_t v) noexcept {
    if (size_ < out_.size()) {
      out_[size_] = v;
    } else {
      overflow_ = true;
    }
    ++size_;
  }
  void put_le(std::uint64_t v, unsigned n) noexcept {
    for (unsigned i = 0; i < n; ++i)
      put(static_cast<std::uint8_t>(v >> (8 * i)));
  }

  std::span<std::uint8_t> out_;
  std::size_t size_ = 0;
  bool overflow_ = false;
  std::uint8_t accumulator_ = 0;
  unsigned bit_ = 0;
};

// Counts bytes only (the exact measure of the same serialize function).
class MeasureStream {
 public:
  static constexpr bool kIsWriting = true;
  static constexpr bool kIsReading = false;
  void bits(std::uint64_t, unsigned count) noexcept { bits_ += count; }
  void align() noexcept { bits_ = (bits_ + 7) / 8 * 8; }
  void u8(std::uint8_t) noexcept { bits_ += 8; }
  void u16(std::uint16_t) noexcept { bits_ += 16; }
  void u32(std::uint32_t) noexcept { bits_ += 32; }
  void i16(std::int16_t) noexcept { bits_ += 16; }
  void f32(float) noexcept { bits_ += 32; }
  void f64(double) noexcept { bits_ += 64; }
  std::size_t size() const noexcept { return (bits_ + 7) / 8; }

 private:
  std::size_t bits_ = 0;
};

class ReadStream {
 public:
  static constexpr bool kIsWriting = false;
  static constexpr bool kIsReading = true;

  explicit ReadStream(std::span<const std::uint8_t> in) noexcept : in_(in) {}

  // Reads `count` bits (count <= 64), up to a byte at a time; a byte is fetched only when its
  // first bit is needed, exactly as reading bit by bit would (same kTruncated behaviour).
  std::uint64_t bits(unsigned count) noexcept {
    std::uint64_t value = 0;
    unsigned got = 0;
    while (got < count) {
      if (bit_ == 0)
        current_ = get();
      const unsigned room = 8 - bit_;
      const unsigned n = count - got < room ? count - got : room;
      const std::uint64_t chunk = (static_cast<unsigned>(current_) >> bit_) & ((1u << n) - 1u);
      value |= chunk << got;
      got += n;
      bit_ = (bit_ + n) & 7u;
    }
    return value;
  }
  // Skips to the next byte; the skipped padding bits must be zero (else kOutOfRange).
  void align() noexcept {
    if (bit_ != 0) {
      if ((current_ >> bit_) != 0)
        fail(DecodeError::kOutOfRange);
      bit_ = 0;
    }
  }
  std::uint8_t u8() noexcept { return get(); }
  std::uint16_t u16() noexcept { return static_cast<std::uint16_t>(get_le(2)); }
  std::uint32_t u32() noexcept { return static_cast<std::uint32_t>(get_le(4)); }
  std::int16_t i16() noexcept { return static_cast<std::int16_t>(get_le(2)); }
  float f32() noexcept { return std::bit_cast<float>(static_cast<std::uint32_t>(get_le(4))); }
  double f64() noexcept { return std::bit_cast<double>(get_le(8)); }

  std::size_t remaining() const noexcept { return in_.size() - position_; }
  std::size_t position() const noexcept { return position_; }
  // The first error wins; later reads return 0.
  void fail(DecodeError e) noexcept {
    if (error_ == DecodeError::kNone)
      error_ = e;
  }
  DecodeError error() const noexcept { return error_; }
  bool ok() const noexcept { return error_ == DecodeError::kNone; }

 private:
  std::uint8_t get() noexcept {
    if (position_ >= in_.size()) {
      fail(DecodeError::kTruncated);
      return 0;
    }
    return in_[position_++];
  }
  std::uint64_t get_le(unsigned n) noexcept {
    std::uint64_t v = 0;
    for (unsigned i = 0; i < n; ++i)
      v |= std::uint64_t{get()} << (8 * i);
    return v;
  }

  std::span<const std::uint8_t> in_;
  std::size_t position_ = 0;
  DecodeError error_ = DecodeError::kNone;
  std::uint8_t current_ = 0;
  unsigned bit_ = 0;
};

}  // namespace embody::proto::detail
