// Cameras as DESIGN.md §5 defines them (OpenCV axes, pinhole), built like core/src/camera.cpp:
// look-at and orbit, plus an orbit/zoom controller for the canvas.
const DEG = Math.PI / 180;

export function lookAt(eye, target, width, height, fovYDegrees) {
  const fy = 0.5 * height / Math.tan(0.5 * fovYDegrees * DEG);
  const norm = (v) => { const n = Math.hypot(...v); return v.map((x) => x / n); };
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const forward = norm([target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]]);
  let up = [0, 1, 0];
  if (Math.abs(forward[1]) > 0.999) up = [0, 0, forward[1] > 0 ? 1 : -1];
  const right = norm(cross(forward, up));
  const down = cross(forward, right);
  const R = [right, down, forward];
  const m = [];
  for (let r = 0; r < 3; r++) m.push(R[r][0], R[r][1], R[r][2], -(R[r][0] * eye[0] + R[r][1] * eye[1] + R[r][2] * eye[2]));
  return { width, height, fx: fy, fy, cx: 0.5 * width, cy: 0.5 * height, worldToCamera: m };
}

// Azimuth 0 looks from +Z (the avatar's front); elevation lifts the eye.
export function orbit(target, azimuthDeg, elevationDeg, distance, width, height, fovYDegrees = 40) {
  const az = azimuthDeg * DEG, el = elevationDeg * DEG;
  const eye = [target[0] + distance * Math.cos(el) * Math.sin(az), target[1] + distance * Math.sin(el),
    target[2] + distance * Math.cos(el) * Math.cos(az)];
  return lookAt(eye, target, width, height, fovYDegrees);
}

// Checks a camera object given from outside (URL, test hook): the same rules as validate_camera.
export function checkCamera(c) {
  const ok = c && Number.isInteger(c.width) && Number.isInteger(c.height) && c.width >= 1 && c.height >= 1 && c.width <= 4096 &&
    c.height <= 4096 && c.fx > 0 && c.fy > 0 && Number.isFinite(c.fx) && Number.isFinite(c.fy) && Number.isFinite(c.cx) &&
    Number.isFinite(c.cy) && Array.isArray(c.worldToCamera) && c.worldToCamera.length === 12 && c.worldToCamera.every(Number.isFinite);
  if (!ok) throw new Error('camera: needs integer width/height in 1..4096, positive fx/fy, finite cx/cy and 12 finite world_to_camera values');
  return c;
}

// Mouse: drag to orbit, wheel to zoom, shift-drag (or right-drag) to pan the target. Touch: one
// finger orbits, a pinch zooms (the distance follows the fingers' spread), two fingers moving
// together pan.
export class OrbitController {
  constructor(element, { target = [0, 0.9, 0], azimuth = 0, elevation = 5, distance = 3.2, fov = 40 } = {}) {
    Object.assign(this, { target: [...target], azimuth, elevation, distance, fov });
    this.changed = true;
    const pointers = new Map();   // pointer id -> [x, y]
    let pan = false;              // a mouse drag that pans
    let pinch = null;             // { spread, mid } of the last two-finger move
    const two = () => {
      const [a, b] = [...pointers.values()];
      return { spread: Math.hypot(a[0] - b[0], a[1] - b[1]), mid: [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2] };
    };
    element.addEventListener('pointerdown', (e) => {
      pointers.set(e.pointerId, [e.clientX, e.clientY]);
      pan = e.shiftKey || e.button === 2;
      pinch = pointers.size === 2 ? two() : null;
      element.setPointerCapture(e.pointerId);
    });
    const up = (e) => {
      pointers.delete(e.pointerId);
      pinch = pointers.size === 2 ? two() : null;
    };
    element.addEventListener('pointerup', up);
    element.addEventListener('pointercancel', up);
    element.addEventListener('contextmenu', (e) => e.preventDefault());
    element.addEventListener('pointermove', (e) => {
      const last = pointers.get(e.pointerId);
      if (!last) return;
      const dx = e.clientX - last[0], dy = e.clientY - last[1];
      pointers.set(e.pointerId, [e.clientX, e.clientY]);
      if (pointers.size >= 2) {
        if (pointers.size !== 2) return;
        const now = two();
        if (pinch && pinch.spread > 0 && now.spread > 0) this.zoom(pinch.spread / now.spread);
        if (pinch) this.pan(now.mid[0] - pinch.mid[0], now.mid[1] - pinch.mid[1]);
        pinch = now;
      } else if (pan) {
        this.pan(dx, dy);
      } else {
        this.azimuth -= dx * 0.4;
        this.elevation = Math.max(-85, Math.min(85, this.elevation + dy * 0.3));
        this.changed = true;
      }
    });
    element.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.zoom(Math.exp(e.deltaY * 0.001));
    }, { passive: false });
  }

  // Moves the eye `factor` times as far from the target.
  zoom(factor) {
    this.distance = Math.max(0.3, Math.min(200, this.distance * factor));
    this.changed = true;
  }

  // Slides the target with the screen, by pixels of movement.
  pan(dx, dy) {
    const s = this.distance * 0.002;
    const az = this.azimuth * DEG;
    this.target[0] -= s * dx * Math.cos(az);
    this.target[2] += s * dx * Math.sin(az);
    this.target[1] += s * dy;
    this.changed = true;
  }

  camera(width, height) {
    return orbit(this.target, this.azimuth, this.elevation, this.distance, width, height, this.fov);
  }
}
