// Join tokens: room "." user "." expiry "." base64url(HMAC-SHA256(secret,
// "embody-join-v1|" room "|" user "|" expiry)). Structure only (see docs/protocol.md).
import { MAX_IDENTIFIER_BYTES, MAX_TOKEN_BYTES, type Result } from './wire';

export const TOKEN_SIGNING_PREFIX = 'embody-join-v1|';

export interface JoinToken {
  room: string; user: string; expiry: number; signature: string; signing_input: string;
}

export function isIdentifier(s: string): boolean {
  return s.length > 0 && s.length <= MAX_IDENTIFIER_BYTES && /^[A-Za-z0-9_-]+$/.test(s);
}

const ALPHABET = 'ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_';

export function base64urlEncode(bytes: Uint8Array): string {
  let out = '';
  let acc = 0;
  let bits = 0;
  for (const b of bytes) {
    acc = (acc << 8) | b;
    bits += 8;
    while (bits >= 6) {
      bits -= 6;
      out += ALPHABET[(acc >> bits) & 63];
    }
    acc &= (1 << bits) - 1;
  }
  if (bits > 0) out += ALPHABET[(acc << (6 - bits)) & 63];
  return out;
}

/** null on foreign characters, padding, impossible lengths or non-zero tail bits. */
export function base64urlDecode(text: string): Uint8Array | null {
  if (text.length % 4 === 1) return null;
  const out: number[] = [];
  let acc = 0;
  let bits = 0;
  for (const ch of text) {
    const v = ALPHABET.indexOf(ch);
    if (v < 0) return null;
    acc = (acc << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push((acc >> bits) & 255);
      acc &= (1 << bits) - 1;
    }
  }
  if (acc !== 0) return null;
  return Uint8Array.from(out);
}

export function joinTokenSigningInput(room: string, user: string, expiry: number): string {
  return `${TOKEN_SIGNING_PREFIX}${room}|${user}|${expiry}`;
}

export function parseJoinToken(text: string): Result<JoinToken> {
  if (text.length > MAX_TOKEN_BYTES) return { ok: false, error: 'oversized' };
  const parts = text.split('.');
  const bad = { ok: false as const, error: 'bad_token' as const };
  if (parts.length !== 4) return bad;
  const [room, user, expiry, signature] = parts;
  if (!isIdentifier(room) || !isIdentifier(user)) return bad;
  if (!/^(0|[1-9][0-9]{0,11})$/.test(expiry)) return bad;
  const mac = signature.length === 43 ? base64urlDecode(signature) : null;
  if (!mac || mac.length !== 32) return bad;
  const e = Number(expiry);
  return {
    ok: true,
    value: { room, user, expiry: e, signature, signing_input: joinTokenSigningInput(room, user, e) },
  };
}

export function formatJoinToken(room: string, user: string, expiry: number, mac: Uint8Array): string {
  return `${room}.${user}.${expiry}.${base64urlEncode(mac)}`;
}
