// Mode shapes in the 3D view: GET /api/modes for the mechanism at the present
// joint angle, then one mode animated about the rigid pose, its real frequency
// shown (the animation runs at 1 Hz so that any mode can be seen). A mode's shape
// is over the coordinates u7 … u30 and q (model/modes.h): node n's DOFs are the
// labels u(6(n−1)+1) … u(6(n−1)+6), global translations [m] and small rotations
// [rad] (model/node_poses.h); the q entry turns the arm about the first joint's axis.
const VISUAL_HZ = 1.0;
const AMPLITUDE = 0.05;  // [m] of the largest node translation, as drawn

export class ModeAnimator {
  constructor(scene) {
    this.scene = scene;
    this.n = scene.nodes.length;
    this.out = new Float64Array(7 * this.n);
    this.mode = null;
  }

  /** Loads the modes at q [rad] (one joint); returns [{index, frequency_hz, damping, oscillatory}]. */
  async load(mechanism, q) {
    const res = await fetch(`/api/modes?mechanism=${encodeURIComponent(mechanism)}&q=${(q * 180) / Math.PI}&count=12`);
    const j = await res.json();
    if (!res.ok) throw new Error(j.detail || res.status);
    this.coordinates = j.coordinates;
    this.modes = j.modes;
    return j.modes.map((m, index) => ({ index, ...m }));
  }

  /** Chooses a mode (null: none); scales it so its largest translation is AMPLITUDE. */
  select(index) {
    if (index === null || !this.modes?.[index]) {
      this.mode = null;
      return;
    }
    const shape = this.modes[index].shape, c = this.coordinates;
    const dof = new Float64Array(6 * this.n);
    for (let n = 0; n < this.n; n++) {
      for (let k = 0; k < 6; k++) {
        const i = c.indexOf(`u${6 * n + k + 1}`);
        dof[6 * n + k] = i < 0 ? 0 : shape[i];
      }
    }
    let peak = 0;
    for (let n = 0; n < this.n; n++) peak = Math.max(peak, Math.hypot(dof[6 * n], dof[6 * n + 1], dof[6 * n + 2]));
    const iq = c.indexOf("q");
    this.mode = { dof, q: iq < 0 ? 0 : shape[iq], scale: peak > 0 ? AMPLITUDE / peak : 0, frequency: this.modes[index].frequency_hz };
  }

  /** The rigid poses displaced by the mode at wall time t [s]; null when no mode is chosen. */
  poses(rigid, t) {
    if (!this.mode) return null;
    const { dof, q, scale } = this.mode;
    const s = scale * Math.sin(2 * Math.PI * VISUAL_HZ * t);
    const j = this.scene.joints[0];
    const [ax, ay, az] = j ? j.axis0 : [0, 0, 1], [px, py, pz] = j ? j.point0 : [0, 0, 0];
    const th = s * q, c = Math.cos(th), sn = Math.sin(th);
    const o = this.out;
    for (let n = 0; n < this.n; n++) {
      const b = 7 * n;
      let x = rigid[b] + s * dof[6 * n], y = rigid[b + 1] + s * dof[6 * n + 1], z = rigid[b + 2] + s * dof[6 * n + 2];
      if (!this.scene.nodes[n].fixed && th !== 0) {  // Rodrigues about the joint axis
        const vx = x - px, vy = y - py, vz = z - pz;
        const d = ax * vx + ay * vy + az * vz;
        const cx = ay * vz - az * vy, cy = az * vx - ax * vz, cz = ax * vy - ay * vx;
        x = px + vx * c + cx * sn + ax * d * (1 - c);
        y = py + vy * c + cy * sn + ay * d * (1 - c);
        z = pz + vz * c + cz * sn + az * d * (1 - c);
      }
      o[b] = x; o[b + 1] = y; o[b + 2] = z;
      // Orientation: the small rotation (θ + q·axis)·s, composed on the left (first order).
      const rx = s * dof[6 * n + 3] + th * ax, ry = s * dof[6 * n + 4] + th * ay, rz = s * dof[6 * n + 5] + th * az;
      const w = rigid[b + 3], qx = rigid[b + 4], qy = rigid[b + 5], qz = rigid[b + 6];
      // dq = (1, r/2) ⊗ q
      const hw = 0.5;
      let nw = w - hw * (rx * qx + ry * qy + rz * qz);
      let nx = qx + hw * (rx * w + ry * qz - rz * qy);
      let ny = qy + hw * (ry * w + rz * qx - rx * qz);
      let nz = qz + hw * (rz * w + rx * qy - ry * qx);
      const norm = Math.hypot(nw, nx, ny, nz);
      o[b + 3] = nw / norm; o[b + 4] = nx / norm; o[b + 5] = ny / norm; o[b + 6] = nz / norm;
    }
    return o;
  }
}
