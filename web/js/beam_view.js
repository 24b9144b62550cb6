// The 3D view of a mechanism: its beam elements as bars of their true rectangular
// section, bent and twisted between the nodes by the beam element's own cubic
// (Hermite) shape functions for bending and a linear blend for torsion — the
// Euler–Bernoulli element of model/beam_element.h — from the node poses of each
// frame (docs/protocol.md §3.4, §6). Ghosts show the rigid (ERLS) pose and the
// reference pose (the rigid pose turned about the motor axis to the reference
// angle); the deformation is drawn exaggerated ×k about a base pose, the static
// equilibrium (the sag under gravity, at true scale) unless asked for the rigid one:
// drawn = base + k·(deformed − base).
// Geometry buffers are made once; updating them allocates nothing.
import * as THREE from "/node_modules/three/build/three.module.js";

const SEGMENTS = 16;  // per element
const CORNERS = [[1, 1], [-1, 1], [-1, -1], [1, -1]];  // of the section, in half-widths and half-thicknesses

// Scratch objects reused every frame (no allocation per frame).
const qa = new THREE.Quaternion(), qb = new THREE.Quaternion(), qr = new THREE.Quaternion();
const va = new THREE.Vector3(), vb = new THREE.Vector3(), vc = new THREE.Vector3();
const pa = new THREE.Vector3(), pb = new THREE.Vector3(), ma = new THREE.Vector3(), mb = new THREE.Vector3();
const ya = new THREE.Vector3(), yb = new THREE.Vector3(), za = new THREE.Vector3(), zb = new THREE.Vector3();
const p = new THREE.Vector3(), d = new THREE.Vector3(), y = new THREE.Vector3(), z = new THREE.Vector3();
const qd = new THREE.Quaternion();

/** Quaternion of node `i` (0-based) from a pose array (x, y, z, w, qx, qy, qz per node). */
function readPose(poses, i, pos, quat) {
  const o = 7 * i;
  pos.set(poses[o], poses[o + 1], poses[o + 2]);
  quat.set(poses[o + 4], poses[o + 5], poses[o + 6], poses[o + 3]);
}

/** base + k·(deformed − base) for a position and a rotation (angle scaled by k). */
function exaggerate(posR, quatR, posD, quatD, k, pos, quat) {
  pos.copy(posD).sub(posR).multiplyScalar(k).add(posR);
  qr.copy(quatR).invert().premultiply(quatD);  // deformed = qr · rigid
  if (qr.w < 0) qr.set(-qr.x, -qr.y, -qr.z, -qr.w);
  const angle = 2 * Math.acos(Math.min(1, qr.w));
  const s = Math.sqrt(Math.max(0, 1 - qr.w * qr.w));
  if (s < 1e-12) {
    quat.copy(quatR);
  } else {
    vc.set(qr.x / s, qr.y / s, qr.z / s);
    qr.setFromAxisAngle(vc, angle * k);
    quat.copy(qr).multiply(quatR);
  }
}

class Bar {
  constructor(element, material) {
    this.e = element;
    this.a = element.nodes[0] - 1;
    this.b = element.nodes[1] - 1;
    const R = element.R0;  // rows
    this.x0 = new THREE.Vector3(R[0][0], R[1][0], R[2][0]);
    this.y0 = new THREE.Vector3(R[0][1], R[1][1], R[2][1]);
    this.z0 = new THREE.Vector3(R[0][2], R[1][2], R[2][2]);
    const n = (SEGMENTS + 1) * 4;
    this.positions = new Float32Array(3 * n);
    const index = [];
    for (let s = 0; s < SEGMENTS; s++) {
      for (let c = 0; c < 4; c++) {
        const i0 = 4 * s + c, i1 = 4 * s + ((c + 1) % 4), j0 = i0 + 4, j1 = i1 + 4;
        index.push(i0, j0, i1, i1, j0, j1);
      }
    }
    index.push(0, 2, 1, 0, 3, 2);  // end caps
    const e0 = 4 * SEGMENTS;
    index.push(e0, e0 + 1, e0 + 2, e0, e0 + 2, e0 + 3);
    this.geometry = new THREE.BufferGeometry();
    this.geometry.setAttribute("position", new THREE.BufferAttribute(this.positions, 3));
    this.geometry.setIndex(index);
    this.mesh = new THREE.Mesh(this.geometry, material);
    this.mesh.castShadow = true;
    this.mesh.frustumCulled = false;
  }

  /**
   * Fills the bar from the two end poses (positions, quaternions); L [m] is the
   * element's length now (the rigid chord: a length_scale plant changes it).
   */
  update(posA, quatA, posB, quatB, L) {
    const hw = this.e.width / 2, ht = this.e.thickness / 2;
    pa.copy(posA);
    pb.copy(posB);
    ma.copy(this.x0).applyQuaternion(quatA).multiplyScalar(L);
    mb.copy(this.x0).applyQuaternion(quatB).multiplyScalar(L);
    ya.copy(this.y0).applyQuaternion(quatA);
    yb.copy(this.y0).applyQuaternion(quatB);
    za.copy(this.z0).applyQuaternion(quatA);
    zb.copy(this.z0).applyQuaternion(quatB);
    const P = this.positions;
    for (let s = 0; s <= SEGMENTS; s++) {
      const u = s / SEGMENTS, u2 = u * u, u3 = u2 * u;
      // Hermite: position and its derivative (the tangent).
      p.copy(pa).multiplyScalar(2 * u3 - 3 * u2 + 1)
        .addScaledVector(ma, u3 - 2 * u2 + u)
        .addScaledVector(pb, -2 * u3 + 3 * u2)
        .addScaledVector(mb, u3 - u2);
      d.copy(pa).multiplyScalar(6 * u2 - 6 * u)
        .addScaledVector(ma, 3 * u2 - 4 * u + 1)
        .addScaledVector(pb, -6 * u2 + 6 * u)
        .addScaledVector(mb, 3 * u2 - 2 * u).normalize();
      // Section axes: the ends' blended (torsion linear along the element), square to the tangent.
      y.copy(ya).multiplyScalar(1 - u).addScaledVector(yb, u);
      y.addScaledVector(d, -y.dot(d)).normalize();
      z.crossVectors(d, y);
      if (z.dot(za) * (1 - u) + z.dot(zb) * u < 0) z.negate();
      for (let c = 0; c < 4; c++) {
        const o = 3 * (4 * s + c);
        const cy = CORNERS[c][0] * hw, cz = CORNERS[c][1] * ht;
        P[o] = p.x + cy * y.x + cz * z.x;
        P[o + 1] = p.y + cy * y.y + cz * z.y;
        P[o + 2] = p.z + cy * y.z + cz * z.z;
      }
    }
    this.geometry.attributes.position.needsUpdate = true;
    this.geometry.computeBoundingSphere();
  }
}

export class BeamView {
  /** scene: the layout's "scene" object (server/scene_export.h). */
  constructor(threeScene, scene) {
    this.scene = scene;
    this.group = new THREE.Group();
    threeScene.add(this.group);
    const solid = new THREE.MeshStandardMaterial({ color: 0x4f86c6, metalness: 0.2, roughness: 0.5, flatShading: true });
    const ghost = new THREE.MeshBasicMaterial({ color: 0x999999, transparent: true, opacity: 0.25, depthWrite: false });
    const refGhost = new THREE.MeshBasicMaterial({ color: 0xe08020, transparent: true, opacity: 0.3, depthWrite: false });
    this.bars = scene.elements.map((e) => new Bar(e, solid));
    this.ghosts = scene.elements.map((e) => new Bar(e, ghost));
    this.refGhosts = scene.elements.map((e) => new Bar(e, refGhost));
    for (const b of [...this.bars, ...this.ghosts, ...this.refGhosts]) {
      b.mesh.castShadow = b.mesh.material === solid;
      this.group.add(b.mesh);
    }
    this.exaggeration = 1;
    this.k = 1;  // the exaggeration of the last update
    this.nodes = scene.nodes.length;
    this.pos = Array.from({ length: this.nodes }, () => new THREE.Vector3());
    this.quat = Array.from({ length: this.nodes }, () => new THREE.Quaternion());
    this.rpos = Array.from({ length: this.nodes }, () => new THREE.Vector3());
    this.rquat = Array.from({ length: this.nodes }, () => new THREE.Quaternion());
    this.fpos = Array.from({ length: this.nodes }, () => new THREE.Vector3());
    this.fquat = Array.from({ length: this.nodes }, () => new THREE.Quaternion());
    this.bpos = Array.from({ length: this.nodes }, () => new THREE.Vector3());  // the base of the exaggeration
    this.bquat = Array.from({ length: this.nodes }, () => new THREE.Quaternion());
    // The motor: a cylinder on the first joint's axis (the reference ghost turns about it).
    const j = scene.joints[0];
    this.axisPoint = new THREE.Vector3(...(j ? j.point0 : [0, 0, 0]));
    this.axis = new THREE.Vector3(...(j ? j.axis0 : [0, 0, 1]));
    this.showReference = Boolean(j);
    if (j) {
      const motor = new THREE.Mesh(new THREE.CylinderGeometry(0.03, 0.03, 0.06, 24),
        new THREE.MeshStandardMaterial({ color: 0x333333 }));
      motor.position.set(...j.point0);
      motor.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), new THREE.Vector3(...j.axis0));
      motor.translateY(-0.03);
      this.group.add(motor);
      // The base the motor stands on: a 12 × 12 × 2 cm plate below it, square to the axis.
      const base = new THREE.Mesh(new THREE.BoxGeometry(0.12, 0.02, 0.12), new THREE.MeshStandardMaterial({ color: 0x777777 }));
      base.quaternion.copy(motor.quaternion);
      base.position.copy(motor.position);
      base.translateY(-0.04);
      base.castShadow = true;
      this.group.add(base);
    }
    const g = new THREE.Vector3(...scene.gravity);
    this.gravityArrow = new THREE.ArrowHelper(g.clone().normalize(), new THREE.Vector3(-0.35, 0.45, 0), 0.15, 0x888888);
    this.gravityArrow.visible = g.lengthSq() > 0;
    this.group.add(this.gravityArrow);
    this.forceArrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1, 0xd04040);
    this.forceArrow.visible = false;
    this.group.add(this.forceArrow);
  }

  /** Node (0-based) position as drawn now (deformation exaggerated). */
  nodePosition(i) { return this.pos[i]; }

  /** Node (0-based) position as it is (the drawing's exaggeration undone), a new vector. */
  truePosition(i) {
    return this.pos[i].clone().sub(this.bpos[i]).divideScalar(this.k).add(this.bpos[i]);
  }

  /**
   * Draws a frame: poses and rigid poses (7 per node), deformation ×k about
   * basePoses (the frame's equilibrium poses; the rigid ones when omitted); the
   * reference ghost is the rigid pose turned by refOffset = reference − q [rad]
   * about the first joint's axis (null hides it; hidden too while it lies on
   * the rigid ghost, |refOffset| < 0.05°).
   */
  update(poses, rigidPoses, k = this.exaggeration, refOffset = null, basePoses = rigidPoses) {
    if (poses.length !== 7 * this.nodes) return;
    this.k = k;
    const hasRef = this.showReference && refOffset !== null && Number.isFinite(refOffset);
    const showRef = hasRef && Math.abs(refOffset) > 0.05 * Math.PI / 180;
    if (hasRef) qd.setFromAxisAngle(this.axis, refOffset);
    for (let i = 0; i < this.nodes; i++) {
      readPose(rigidPoses, i, this.rpos[i], this.rquat[i]);
      readPose(basePoses, i, this.bpos[i], this.bquat[i]);
      readPose(poses, i, va, qa);
      exaggerate(this.bpos[i], this.bquat[i], va, qa, k, this.pos[i], this.quat[i]);
      if (hasRef) {
        this.fpos[i].copy(this.rpos[i]).sub(this.axisPoint).applyQuaternion(qd).add(this.axisPoint);
        this.fquat[i].copy(this.rquat[i]).premultiply(qd);
      }
    }
    for (let e = 0; e < this.bars.length; e++) {
      const { a, b } = this.bars[e], L = this.rpos[a].distanceTo(this.rpos[b]);
      this.bars[e].update(this.pos[a], this.quat[a], this.pos[b], this.quat[b], L);
      this.ghosts[e].update(this.rpos[a], this.rquat[a], this.rpos[b], this.rquat[b], L);
      this.refGhosts[e].mesh.visible = showRef;
      if (hasRef) this.refGhosts[e].update(this.fpos[a], this.fquat[a], this.fpos[b], this.fquat[b], L);
    }
  }

  /** Node (0-based) position in the reference ghost (valid after an update with a refOffset). */
  referencePosition(i) { return this.fpos[i]; }

  /** The applied live force [N] at node (1-based; 0 hides it), drawn 2 cm per newton. */
  showForce(node, fx, fy, fz) {
    const f = Math.hypot(fx, fy, fz);
    if (!node || !(f > 1e-9)) {  // (NaN: a column the frames do not carry yet)
      this.forceArrow.visible = false;
      return;
    }
    vb.set(fx / f, fy / f, fz / f);
    this.forceArrow.setDirection(vb);
    this.forceArrow.setLength(Math.min(0.02 * f, 0.5), 0.03, 0.015);
    this.forceArrow.position.copy(this.pos[node - 1]);
    this.forceArrow.visible = true;
  }
}
