// Vite builds the viewer into dist/ (served by embody-server at `/`); Vitest runs the unit tests
// (the e2e test under test/e2e is run by scripts/e2e against a real server, not by Vitest).
import { defineConfig } from 'vitest/config';

export default defineConfig({
  base: './',
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    target: 'es2022',
    chunkSizeWarningLimit: 1024,
  },
  server: {
    // `npm run dev` proxies the WebSocket to a local embody-server on 8080.
    proxy: { '/v1': { target: 'ws://127.0.0.1:8080', ws: true } },
  },
  test: {
    include: ['test/**/*.test.ts'],
    exclude: ['test/e2e/**', 'node_modules/**'],
    environment: 'node',
  },
});
