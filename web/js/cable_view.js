// The 3D view of a planar cable robot (the Feriba-3, thesis ch. 7) from a cable
// session's layout.cable (docs/protocol.md): the frame (its inner rectangle on
// the air table), the pulleys, the disc with a mark at its orientation θ, and the
// cables from each pulley's tangent point to the rim's, coloured by their commanded
// tension on a scale from tension_min (blue) to tension_max (red). A cable at
// tension_max or beyond a limit, or every cable while the wrench is infeasible, is
// drawn thick; one at tension_min a little thicker (the closed-form and minimum-norm
// tension calculations keep the least tensioned cable there, so it is no alarm). The
// reference path (layout.cable.path), the reference point and a trace of the disc's
// recent positions lie on the plane.
//
// The robot's plane is horizontal: robot (x, y) is world (x, PLANE_Y, −y), so the
// robot's z (θ counter-clockwise) is the world's up (+y) and a camera looking down
// sees x to the right and y away from it. The tangent points are those of
// model/cable_robot.cpp (an external common tangent of rim and pulley on the
// cable's rim_side). Geometry is made once; an update allocates nothing.
import * as THREE from "/node_modules/three/build/three.module.js";

export const PLANE_Y = 0;          // world height of the robot's plane [m]
const TRACE_POINTS = 800;          // the disc's trace: 4 s at one point per 5 ms
const CABLE_RADIUS = 0.003;        // [m] as drawn
const AT_LIMIT_SCALE = 2.5;        // a cable at T_max, beyond a limit or infeasible: this much thicker
const AT_MIN_SCALE = 1.7;          // a cable at T_min
const LIMIT_EPS = 1e-3;            // [N]: "at a limit" within this
/** The chart colours of the cables (legend, charts, the numbers at the pulleys). */
export const CABLE_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#17becf"];

/** Robot (x, y) [m] → world point (into `out`, a THREE.Vector3). */
export function toWorld(x, y, out) { return out.set(x, PLANE_Y, -y); }
/** World point → robot [x, y] [m]. */
export function toRobot(v) { return [v.x, -v.z]; }

// sRGB of HSL (h in degrees, s, l in 0…1) as 0xRRGGBB: the same colour as CSS hsl().
function hslHex(h, s, l) {
  const a = s * Math.min(l, 1 - l);
  const f = (n) => {
    const k = (n + h / 30) % 12;
    return Math.round(255 * (l - a * Math.max(-1, Math.min(k - 3, 9 - k, 1))));
  };
  return (f(0) << 16) | (f(8) << 8) | f(4);
}

/** A tension T [N] on the scale tmin (blue, hue 230°) … tmax (red, hue 0°), clamped: 0xRRGGBB (sRGB). */
export function tensionHex(T, tmin, tmax) {
  const u = Number.isFinite(T) && tmax > tmin ? Math.max(0, Math.min(1, (T - tmin) / (tmax - tmin))) : 0;
  return hslHex(230 * (1 - u), 0.85, 0.45);
}
export const hexCss = (hex) => `#${hex.toString(16).padStart(6, "0")}`;
/** The scale as a CSS linear-gradient (tmin on the left). */
export function tensionGradient() {
  const stops = [];
  for (let k = 0; k <= 8; k++) stops.push(hexCss(tensionHex(k / 8, 0, 1)));
  return `linear-gradient(to right, ${stops.join(", ")})`;
}

/**
 * Where cable i leaves the rim and the pulley for the disc centre at (x, y)
 * (model/cable_robot.cpp): d = c − p, δ = s (r_p − r), L = √(|d|² − δ²),
 * u = (L d − δ d⊥) / |d|² (rim → pulley, d⊥ = d turned +90°), n = −s u⊥;
 * rim point a = p + r n, pulley point b = c + r_p n (b − a = L u). With r_p = r
 * the cable is parallel to c − p, offset by r on its side. Writes [ax, ay, bx, by]
 * into out; returns false where the pulley overlaps the disc (nothing to draw).
 */
export function tangentPoints(cable, i, x, y, out) {
  const [cx, cy] = cable.pulleys[i], s = cable.rim_side[i], r = cable.radius, rp = cable.pulley_radius;
  const dx = cx - x, dy = cy - y, D2 = dx * dx + dy * dy, delta = s * (rp - r);
  if (!(D2 > (r + rp) * (r + rp))) return false;
  const L = Math.sqrt(D2 - delta * delta);
  const ux = (L * dx + delta * dy) / D2, uy = (L * dy - delta * dx) / D2;  // d⊥ = (−dy, dx)
  const nx = s * uy, ny = -s * ux;                                         // −s u⊥, u⊥ = (−uy, ux)
  out[0] = x + r * nx; out[1] = y + r * ny;
  out[2] = cx + rp * nx; out[3] = cy + rp * ny;
  return true;
}

// A number drawn on a sprite (the cable's number at its pulley).
function label(text, colour) {
  const c = document.createElement("canvas");
  c.width = c.height = 64;
  const g = c.getContext("2d");
  g.fillStyle = "#ffffffd0";
  g.beginPath();
  g.arc(32, 32, 26, 0, 2 * Math.PI);
  g.fill();
  g.fillStyle = colour;
  g.font = "bold 40px system-ui, sans-serif";
  g.textAlign = "center";
  g.textBaseline = "middle";
  g.fillText(text, 32, 34);
  const tex = new THREE.CanvasTexture(c);
  tex.colorSpace = THREE.SRGBColorSpace;
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: tex, depthTest: false }));
  sprite.scale.set(0.035, 0.035, 1);
  sprite.renderOrder = 3;
  return sprite;
}

// Scratch (no allocation per frame).
const pa = new THREE.Vector3(), pb = new THREE.Vector3(), dir = new THREE.Vector3();
const UP = new THREE.Vector3(0, 1, 0);
const tp = new Float64Array(4);

export class CableView {
  /** cable: the layout's "cable" object (server/scene_export.h). */
  constructor(threeScene, cable) {
    this.cable = cable;
    this.m = cable.pulleys.length;
    this.group = new THREE.Group();
    threeScene.add(this.group);
    const owned = (this.owned = []);  // geometries, materials, textures to dispose
    const keep = (o) => { owned.push(o); return o; };
    const mesh = (geometry, material) => new THREE.Mesh(keep(geometry), keep(material));
    const r = cable.radius, rp = cable.pulley_radius;
    const [x0, y0] = cable.frame_min, [x1, y1] = cable.frame_max;

    // The air table inside the frame's inner edges, and the frame around it out to the pulleys.
    const TOP = PLANE_Y - 0.008, THICK = 0.01;
    const table = mesh(new THREE.BoxGeometry(x1 - x0, THICK, y1 - y0), new THREE.MeshStandardMaterial({ color: 0xe3e7ee, roughness: 0.9 }));
    table.position.set((x0 + x1) / 2, TOP - THICK / 2, -(y0 + y1) / 2);
    table.receiveShadow = true;
    this.group.add(table);
    const px = cable.pulleys.map((p) => p[0]), py = cable.pulleys.map((p) => p[1]), pad = rp + 0.03;
    const X0 = Math.min(x0 - 0.02, ...px.map((v) => v - pad)), X1 = Math.max(x1 + 0.02, ...px.map((v) => v + pad));
    const Y0 = Math.min(y0 - 0.02, ...py.map((v) => v - pad)), Y1 = Math.max(y1 + 0.02, ...py.map((v) => v + pad));
    const frameMat = keep(new THREE.MeshStandardMaterial({ color: 0x7d8590, metalness: 0.3, roughness: 0.6 }));
    const strip = (ax, ay, bx, by) => {  // the frame's part over robot [ax, bx] × [ay, by]
      const s = new THREE.Mesh(keep(new THREE.BoxGeometry(bx - ax, THICK, by - ay)), frameMat);
      s.position.set((ax + bx) / 2, TOP - THICK / 2, -(ay + by) / 2);
      s.receiveShadow = true;
      this.group.add(s);
    };
    strip(X0, y1, X1, Y1);  // far side (+y)
    strip(X0, Y0, X1, y0);  // near side (−y)
    strip(X0, y0, x0, y1);  // left
    strip(x1, y0, X1, y1);  // right
    // The inner rectangle itself, a dark line: what the disc must stay inside.
    const edge = keep(new THREE.BufferGeometry().setFromPoints([[x0, y0], [x1, y0], [x1, y1], [x0, y1]].map(([x, y]) =>
      new THREE.Vector3(x, TOP + 0.0005, -y))));
    this.group.add(new THREE.LineLoop(edge, keep(new THREE.LineBasicMaterial({ color: 0x303640 }))));

    // Pulleys: discs of pulley_radius at their centres, the cable's number beside each.
    const pulleyGeom = keep(new THREE.CylinderGeometry(rp, rp, 0.02, 32));
    const pulleyMat = keep(new THREE.MeshStandardMaterial({ color: 0x3a3d42, metalness: 0.4, roughness: 0.4 }));
    const hubGeom = keep(new THREE.CylinderGeometry(0.3 * rp, 0.3 * rp, 0.022, 16));
    const hubMat = keep(new THREE.MeshStandardMaterial({ color: 0xb0b4ba }));
    this.pulleys = cable.pulleys.map(([cx, cy], i) => {
      const p = new THREE.Mesh(pulleyGeom, pulleyMat);
      toWorld(cx, cy, p.position);
      p.castShadow = true;
      p.add(new THREE.Mesh(hubGeom, hubMat));
      this.group.add(p);
      // The number outside the pulley, away from the frame's centre.
      const mx = cx - (x0 + x1) / 2, my = cy - (y0 + y1) / 2, len = Math.hypot(mx, my) || 1;
      const tag = label(String(i + 1), CABLE_COLOURS[i % CABLE_COLOURS.length]);
      owned.push(tag.material, tag.material.map);
      toWorld(cx + (mx / len) * (rp + 0.025), cy + (my / len) * (rp + 0.025), tag.position);
      tag.position.y += 0.02;
      this.group.add(tag);
      return p;
    });

    // Cables: unit cylinders along y, placed, turned and stretched every update.
    const cableGeom = keep(new THREE.CylinderGeometry(1, 1, 1, 8, 1, true));
    this.cables = cable.pulleys.map(() => {
      const c = new THREE.Mesh(cableGeom, keep(new THREE.MeshBasicMaterial({ color: 0x888888 })));
      c.frustumCulled = false;
      this.group.add(c);
      return c;
    });

    // The disc, its orientation mark (body x from the centre to the rim), and a larger
    // invisible disc to grab it by.
    this.disc = mesh(new THREE.CylinderGeometry(r, r, 0.012, 48), new THREE.MeshStandardMaterial({ color: 0x4f86c6, metalness: 0.2, roughness: 0.5 }));
    this.disc.castShadow = true;
    this.discMaterial = this.disc.material;
    const mark = mesh(new THREE.BoxGeometry(0.95 * r, 0.002, 0.005), new THREE.MeshBasicMaterial({ color: 0xffffff }));
    mark.position.set(0.475 * r, 0.0065, 0);
    this.disc.add(mark);
    const dot = mesh(new THREE.CylinderGeometry(0.12 * r, 0.12 * r, 0.003, 12), new THREE.MeshBasicMaterial({ color: 0x1a2a40 }));
    dot.position.y = 0.0065;
    this.disc.add(dot);
    this.grip = mesh(new THREE.CylinderGeometry(2 * r, 2 * r, 0.02, 24), new THREE.MeshBasicMaterial({ visible: false }));
    this.disc.add(this.grip);
    this.group.add(this.disc);

    // The reference path, the disc's trace (both just above the table), the reference point.
    const path = cable.path ?? [];
    this.path = new THREE.Line(keep(new THREE.BufferGeometry().setFromPoints(path.map(([x, y]) => new THREE.Vector3(x, PLANE_Y - 0.006, -y)))),
      keep(new THREE.LineBasicMaterial({ color: 0xe08020 })));
    this.path.visible = path.length > 1;
    this.group.add(this.path);
    this.tracePositions = new Float32Array(3 * TRACE_POINTS);
    this.traceGeom = keep(new THREE.BufferGeometry());
    this.traceGeom.setAttribute("position", new THREE.BufferAttribute(this.tracePositions, 3));
    this.traceGeom.setDrawRange(0, 0);
    this.trace = new THREE.Line(this.traceGeom, keep(new THREE.LineBasicMaterial({ color: 0x2050b0, transparent: true, opacity: 0.7 })));
    this.trace.frustumCulled = false;
    this.group.add(this.trace);
    this.traceCount = 0;
    this.ref = new THREE.Group();
    const refMat = keep(new THREE.MeshBasicMaterial({ color: 0xe06010, side: THREE.DoubleSide, depthTest: false }));
    const ring = new THREE.Mesh(keep(new THREE.RingGeometry(0.006, 0.0095, 24)), refMat);
    ring.rotation.x = -Math.PI / 2;
    const tick = new THREE.Mesh(keep(new THREE.BoxGeometry(0.014, 0.001, 0.002)), refMat);
    tick.position.x = 0.0165;  // along the reference's body x (the group turns by θ_ref)
    for (const o of [ring, tick]) { o.renderOrder = 2; this.ref.add(o); }
    this.ref.position.y = PLANE_Y + 0.009;
    this.ref.visible = false;
    this.group.add(this.ref);

    // The live force on the disc (the spring pull) and the spring to the mouse while dragging.
    this.forceArrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1, 0xd04040);
    this.forceArrow.visible = false;
    this.group.add(this.forceArrow);
    this.springPositions = new Float32Array(6);
    const springGeom = keep(new THREE.BufferGeometry());
    springGeom.setAttribute("position", new THREE.BufferAttribute(this.springPositions, 3));
    this.spring = new THREE.Line(springGeom, keep(new THREE.LineBasicMaterial({ color: 0xd04040 })));
    this.spring.frustumCulled = false;
    this.spring.visible = false;
    this.group.add(this.spring);

    // What the last update drew (the page's debug hooks read these).
    this.pose = [...(cable.home ?? [0, 0, 0])];
    this.tensions = new Array(this.m).fill(NaN);
    this.colours = new Array(this.m).fill("#888888");
    this.atLimit = new Array(this.m).fill(false);  // per cable: "max" (at T_max or beyond a limit), "min" (at T_min) or false
    this.rimPoints = cable.pulleys.map(() => [NaN, NaN]);
    this.pulleyPoints = cable.pulleys.map(() => [NaN, NaN]);
    this.feasible = true;
    this.drawn = 0;  // updates drawn
    this.update(this.pose[0], this.pose[1], this.pose[2], null, true, null);
    this.drawn = 0;
  }

  /**
   * Draws the disc at (x, y) [m], θ [rad]; tensions [N] per cable (null: grey, as
   * none is known); feasible: the wrench was feasible (false: every cable thick, the
   * disc red); ref: [x, y, θ] of the reference or null.
   */
  update(x, y, theta, tensions, feasible, ref) {
    const c = this.cable;
    this.pose[0] = x; this.pose[1] = y; this.pose[2] = theta;
    toWorld(x, y, this.disc.position);
    this.disc.rotation.y = theta;
    this.feasible = feasible;
    this.discMaterial.color.setHex(feasible ? 0x4f86c6 : 0xd03030);
    for (let i = 0; i < this.m; i++) {
      const mesh = this.cables[i];
      if (!tangentPoints(c, i, x, y, tp)) {
        mesh.visible = false;
        continue;
      }
      this.rimPoints[i][0] = tp[0]; this.rimPoints[i][1] = tp[1];
      this.pulleyPoints[i][0] = tp[2]; this.pulleyPoints[i][1] = tp[3];
      toWorld(tp[0], tp[1], pa);
      toWorld(tp[2], tp[3], pb);
      dir.subVectors(pb, pa);
      const len = dir.length();
      mesh.position.addVectors(pa, pb).multiplyScalar(0.5);
      mesh.quaternion.setFromUnitVectors(UP, dir.divideScalar(len));
      const T = tensions ? tensions[i] : NaN;
      const known = Number.isFinite(T);
      // "max": at T_max or beyond either limit; "min": at T_min; false: within.
      const atLimit = !known ? false : T >= c.tension_max - LIMIT_EPS || T < c.tension_min - LIMIT_EPS ? "max"
        : T <= c.tension_min + LIMIT_EPS ? "min" : false;
      const hex = known ? tensionHex(T, c.tension_min, c.tension_max) : 0x888888;
      const k = (atLimit === "max" || !feasible ? AT_LIMIT_SCALE : atLimit === "min" ? AT_MIN_SCALE : 1) * CABLE_RADIUS;
      mesh.scale.set(k, len, k);
      mesh.material.color.setHex(hex);
      mesh.visible = true;
      this.tensions[i] = T;
      this.atLimit[i] = atLimit;
      this.colours[i] = hexCss(hex);
    }
    if (ref && Number.isFinite(ref[0]) && Number.isFinite(ref[1])) {
      this.ref.position.x = ref[0];
      this.ref.position.z = -ref[1];
      this.ref.rotation.y = Number.isFinite(ref[2]) ? ref[2] : 0;
      this.ref.visible = true;
    } else {
      this.ref.visible = false;
    }
    if (this.spring.visible) this.setSpringStart();
    this.drawn++;
  }

  /** Appends a disc position [m] to its trace (the oldest quarter dropped when full). */
  pushTrace(x, y) {
    const P = this.tracePositions;
    if (this.traceCount === TRACE_POINTS) {
      const drop = TRACE_POINTS / 4;
      P.copyWithin(0, 3 * drop);
      this.traceCount -= drop;
    }
    const o = 3 * this.traceCount++;
    P[o] = x; P[o + 1] = PLANE_Y - 0.0055; P[o + 2] = -y;
    this.traceGeom.setDrawRange(0, this.traceCount);
    this.traceGeom.attributes.position.needsUpdate = true;
  }

  clearTrace() {
    this.traceCount = 0;
    this.traceGeom.setDrawRange(0, 0);
  }

  /** The disc centre as drawn, world coordinates (a new vector). */
  discWorld() { return this.disc.position.clone(); }

  /** Cable i's straight part's midpoint as drawn, world coordinates (a new vector). */
  cableMidWorld(i) { return this.cables[i].position.clone(); }

  /** What a pointer may grab: the disc (and a ring around it). */
  pickables() { return [this.disc, this.grip]; }

  /** The live force on the disc [N] in the robot's plane, drawn 2 cm per newton; null hides it. */
  showForce(fx, fy) {
    const f = Math.hypot(fx, fy);
    if (!(f > 1e-9)) {
      this.forceArrow.visible = false;
      return;
    }
    dir.set(fx / f, 0, -fy / f);
    this.forceArrow.setDirection(dir);
    this.forceArrow.setLength(Math.min(0.02 * f, 0.3), 0.02, 0.012);
    this.forceArrow.position.copy(this.disc.position);
    this.forceArrow.position.y += 0.012;
    this.forceArrow.visible = true;
  }

  /** The spring of a drag, from the disc to the target (robot [x, y] m); null hides it. */
  showSpring(target) {
    if (!target) {
      this.spring.visible = false;
      return;
    }
    const P = this.springPositions;
    P[3] = target[0]; P[4] = PLANE_Y + 0.012; P[5] = -target[1];
    this.spring.visible = true;
    this.setSpringStart();
  }

  setSpringStart() {
    const P = this.springPositions;
    P[0] = this.disc.position.x; P[1] = PLANE_Y + 0.012; P[2] = this.disc.position.z;
    this.spring.geometry.attributes.position.needsUpdate = true;
  }

  /**
   * Shows a wrench-feasible workspace map (GET /api/robots/{name}/workspace,
   * hardware/experiment/cable/cable_workspace.h) on the table: cells where every wrench of the box is
   * feasible green (darker with more margin), the others red, no pose clear; null hides it.
   */
  showWorkspace(map) {
    if (this.workspace) {
      this.workspace.removeFromParent();
      for (const o of [this.workspace.geometry, this.workspace.material, this.workspace.material.map]) o.dispose();
      this.workspace = null;
    }
    if (!map) return;
    const nx = map.x.length, ny = map.y.length, span = map.t_max - map.t_min;
    const data = new Uint8Array(4 * nx * ny);
    for (let j = 0; j < ny; ++j) {
      for (let i = 0; i < nx; ++i) {
        const v = map.margin[j][i], o = 4 * (j * nx + i);
        if (v === null) continue;  // alpha 0: the disc does not fit there
        const a = Math.min(1, Math.abs(v) / (0.25 * span));
        if (v >= 0) data.set([40, 160, 70, Math.round(60 + 120 * a)], o);
        else data.set([200, 60, 50, Math.round(40 + 60 * a)], o);
      }
    }
    const tex = new THREE.DataTexture(data, nx, ny, THREE.RGBAFormat);
    tex.magFilter = THREE.NearestFilter;
    tex.needsUpdate = true;
    // Cell centres at the grid points: the plane reaches half a cell beyond them.
    const dx = (map.x[nx - 1] - map.x[0]) / (nx - 1), dy = (map.y[ny - 1] - map.y[0]) / (ny - 1);
    const w = map.x[nx - 1] - map.x[0] + dx, h = map.y[ny - 1] - map.y[0] + dy;
    const plane = new THREE.Mesh(new THREE.PlaneGeometry(w, h),
      new THREE.MeshBasicMaterial({ map: tex, transparent: true, depthWrite: false }));
    plane.rotation.x = -Math.PI / 2;  // the texture's rows (robot y) run along world −z
    toWorld((map.x[0] + map.x[nx - 1]) / 2, (map.y[0] + map.y[ny - 1]) / 2, plane.position);
    plane.position.y = PLANE_Y - 0.0075;
    this.workspace = plane;
    this.workspaceCells = map.feasible_cells;
    this.group.add(plane);
  }

  /** Removes the view from the scene and frees its GPU resources. */
  dispose() {
    this.showWorkspace(null);
    this.group.removeFromParent();
    for (const o of this.owned) o.dispose();
    this.forceArrow.dispose?.();
  }
}
