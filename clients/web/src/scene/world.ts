// The room: renderer, camera, lights, floor grid and the optional mirror (the paper's test scene).
import {
  ACESFilmicToneMapping, Color, DirectionalLight, Fog, GridHelper, HemisphereLight, Mesh,
  MeshStandardMaterial, PCFShadowMap, PerspectiveCamera, PlaneGeometry, Scene, SRGBColorSpace,
  WebGLRenderer, Vector3, BoxGeometry, Group, CanvasTexture, RepeatWrapping,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { Reflector } from 'three/examples/jsm/objects/Reflector.js';

export class World {
  readonly renderer: WebGLRenderer;
  readonly scene = new Scene();
  readonly camera: PerspectiveCamera;
  readonly controls: OrbitControls;
  private mirror: Group | null = null;

  /** `low`: no antialiasing, no shadows, pixel ratio 1 (software rendering, tests). */
  constructor(readonly canvas: HTMLCanvasElement, quality: 'high' | 'low' = 'high') {
    const high = quality === 'high';
    this.renderer = new WebGLRenderer({ canvas, antialias: high });
    this.renderer.setPixelRatio(high ? Math.min(window.devicePixelRatio, 2) : 1);
    this.renderer.outputColorSpace = SRGBColorSpace;
    this.renderer.toneMapping = ACESFilmicToneMapping;
    this.renderer.shadowMap.enabled = high;
    this.renderer.shadowMap.type = PCFShadowMap;
    this.renderer.xr.enabled = true;
    this.renderer.xr.setReferenceSpaceType('local-floor');

    this.scene.background = new Color(0xc9d3dd);
    this.scene.fog = new Fog(0xc9d3dd, 14, 40);

    this.camera = new PerspectiveCamera(50, 1, 0.05, 100);
    this.camera.position.set(0, 2.2, 6);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0, 1, 0);
    this.controls.maxPolarAngle = Math.PI * 0.495;
    this.controls.enableDamping = true;
    this.controls.update();

    const hemi = new HemisphereLight(0xf4f7ff, 0x6b6256, 1.6);
    this.scene.add(hemi);
    const sun = new DirectionalLight(0xffffff, 2.2);
    sun.position.set(4, 9, 6);
    sun.castShadow = true;
    sun.shadow.mapSize.set(1024, 1024);
    const s = sun.shadow.camera;
    s.left = -8; s.right = 8; s.top = 8; s.bottom = -8; s.near = 1; s.far = 30;
    sun.shadow.bias = -0.0005;
    this.scene.add(sun);

    // Floor: a 1 m grid painted into a repeating texture (crisper than line geometry at grazing
    // angles), with a darker 5 m grid on top as lines would be too faint far away.
    const tile = document.createElement('canvas');
    tile.width = tile.height = 256;
    const g = tile.getContext('2d');
    if (g) {
      g.fillStyle = '#e4e0d8';
      g.fillRect(0, 0, 256, 256);
      g.fillStyle = '#a9adb2';
      g.fillRect(0, 0, 256, 4);
      g.fillRect(0, 0, 4, 256);
      g.fillStyle = '#d6d3cc';
      g.fillRect(0, 126, 256, 2);
      g.fillRect(126, 0, 2, 256);
    }
    const tex = new CanvasTexture(tile);
    tex.colorSpace = SRGBColorSpace;
    tex.wrapS = tex.wrapT = RepeatWrapping;
    tex.repeat.set(60, 60);
    tex.anisotropy = this.renderer.capabilities.getMaxAnisotropy();
    const floor = new Mesh(new PlaneGeometry(60, 60), new MeshStandardMaterial({ map: tex, roughness: 0.95 }));
    floor.rotation.x = -Math.PI / 2;
    floor.receiveShadow = true;
    floor.name = 'floor';
    this.scene.add(floor);

    this.resize();
    window.addEventListener('resize', () => this.resize());
  }

  resize(): void {
    const w = this.canvas.clientWidth || window.innerWidth;
    const h = this.canvas.clientHeight || window.innerHeight;
    if (this.renderer.xr.isPresenting) return;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  /** A 5 × 2.2 m mirror standing 4.5 m in front of the origin (−Z), facing +Z (behind the demo bots). */
  setMirror(on: boolean): void {
    if (on && !this.mirror) {
      const g = new Group();
      const w = 5, h = 2.2;
      const reflector = new Reflector(new PlaneGeometry(w, h), {
        textureWidth: 1024, textureHeight: 576, color: new Color(0xb8bcc0), clipBias: 0.003,
      });
      reflector.position.set(0, h / 2 + 0.02, 0);
      g.add(reflector);
      const frameMat = new MeshStandardMaterial({ color: 0x3a3f46, roughness: 0.4 });
      const bar = (bw: number, bh: number, x: number, y: number) => {
        const m = new Mesh(new BoxGeometry(bw, bh, 0.06), frameMat);
        m.position.set(x, y, -0.03);
        g.add(m);
      };
      bar(w + 0.12, 0.06, 0, h + 0.05);
      bar(w + 0.12, 0.06, 0, 0.0);
      bar(0.06, h + 0.1, -w / 2 - 0.03, h / 2 + 0.02);
      bar(0.06, h + 0.1, w / 2 + 0.03, h / 2 + 0.02);
      g.position.set(0, 0, -4.5);
      g.name = 'mirror';
      this.mirror = g;
      this.scene.add(g);
    } else if (!on && this.mirror) {
      this.scene.remove(this.mirror);
      this.mirror.traverse((o) => {
        if (o instanceof Mesh) o.geometry.dispose();
        if (o instanceof Reflector) o.dispose();
      });
      this.mirror = null;
    }
  }

  get mirrorOn(): boolean {
    return this.mirror !== null;
  }

  /** Points the orbit camera at `target` from a distance that shows a group of `radius` metres. */
  frame(target: Vector3, radius: number): void {
    const dist = Math.min(8, Math.max(4, radius * 1.5 + 2.8));
    this.controls.target.set(target.x, 0.9, target.z);
    this.camera.position.set(target.x + dist * 0.3, 1.6 + dist * 0.15, target.z + dist * 0.95);
    this.controls.update();
  }
}
