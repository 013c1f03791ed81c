// The Embody wire protocol for browsers and Node (docs/protocol.md).
export * from './wire';
export * from './binary';
export * from './text';
export * from './token';
