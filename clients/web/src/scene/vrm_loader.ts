// Loading VRM avatars (0.x and 1.0) with @pixiv/three-vrm: the bytes once per source, a fresh
// parsed model per body (a skinned model cannot be shared between two bodies).
import { Mesh, MeshStandardMaterial, type Color, type Object3D } from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { VRMLoaderPlugin, VRMUtils, type VRM } from '@pixiv/three-vrm';

/** The bundled default model (clients/web/tools/make_mannequin.py), relative to the page. */
export const DEFAULT_AVATAR = 'mannequin';
export const DEFAULT_AVATAR_PATH = 'avatars/mannequin.vrm';
/** Largest model the viewer downloads or opens (bytes): a detailed VRM is 10–40 MB. */
export const MAX_VRM_BYTES = 64 * 1024 * 1024;

const bytesCache = new Map<string, Promise<ArrayBuffer>>();

/** Where the model an avatar field names lives: the bundled name, or an http(s) URL; else null. */
export function avatarUrl(avatar: string | undefined, base: string): string | null {
  if (!avatar || avatar === DEFAULT_AVATAR) return new URL(DEFAULT_AVATAR_PATH, base).href;
  try {
    const u = new URL(avatar, base);
    return u.protocol === 'https:' || u.protocol === 'http:' ? u.href : null;
  } catch {
    return null;
  }
}

/** The bytes at `url`, fetched once (no credentials sent; bounded by MAX_VRM_BYTES). */
export function fetchVrmBytes(url: string): Promise<ArrayBuffer> {
  let p = bytesCache.get(url);
  if (!p) {
    p = (async () => {
      const r = await fetch(url, { credentials: 'omit' });
      if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
      const declared = Number(r.headers.get('content-length') ?? 0);
      if (declared > MAX_VRM_BYTES) throw new Error(`${url}: ${declared} bytes is larger than ${MAX_VRM_BYTES}`);
      const b = await r.arrayBuffer();
      if (b.byteLength > MAX_VRM_BYTES) throw new Error(`${url}: larger than ${MAX_VRM_BYTES} bytes`);
      return b;
    })();
    p.catch(() => bytesCache.delete(url)); // a failed download may be retried later
    bytesCache.set(url, p);
  }
  return p;
}

/** Parses a .vrm (GLB) into a new VRM, turned to face +Z (VRM 0.x faces −Z in its file). */
export async function parseVrm(bytes: ArrayBuffer): Promise<VRM> {
  if (bytes.byteLength > MAX_VRM_BYTES) throw new Error(`larger than ${MAX_VRM_BYTES} bytes`);
  const loader = new GLTFLoader();
  loader.register((parser) => new VRMLoaderPlugin(parser));
  const gltf = await loader.parseAsync(bytes, '');
  const vrm = gltf.userData.vrm as VRM | undefined;
  if (!vrm) throw new Error('not a VRM (no VRMC_vrm or VRM extension)');
  VRMUtils.rotateVRM0(vrm);
  vrm.scene.traverse((o: Object3D) => {
    // The bones carry the body far from the mesh's bind-pose bounds: never cull it by them.
    o.frustumCulled = false;
    if (o instanceof Mesh) o.castShadow = true;
  });
  return vrm;
}

/** Colours the default mannequin's "body" material (the user's colour, as the capsules have). */
export function tintMannequin(vrm: VRM, color: Color): void {
  vrm.scene.traverse((o: Object3D) => {
    if (!(o instanceof Mesh)) return;
    for (const m of Array.isArray(o.material) ? o.material : [o.material]) {
      if (m instanceof MeshStandardMaterial && m.name === 'body') m.color.copy(color);
    }
  });
}

/** Frees a model's GPU resources. */
export function disposeVrm(vrm: VRM): void {
  VRMUtils.deepDispose(vrm.scene);
}
