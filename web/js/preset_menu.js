// The experiment preset menu: GET /api/experiments (name, title, runs, system) grouped by
// the thesis chapter its name starts with (fig<N>_…), then the live sessions, then the
// hardware-loop presets — those only when the server has a rig (GET /api/rig url). Each
// option reads "title · run" (the title cut at 70 characters, whole in its tooltip); its
// value is JSON [name, run], as the preset command takes them.

const CHAPTERS = {
  2: "Ch. 2 · the flexible model", 3: "Ch. 3 · LQR", 4: "Ch. 4 · model predictive control",
  5: "Ch. 5 · robust control (H∞, μ)", 6: "Ch. 6 · hybrid force control", 7: "Ch. 7 · the cable robot",
};

/** The group a preset belongs to (null: not shown). */
function groupOf(name, withRig) {
  const m = /^fig(\d+)_/.exec(name);
  if (m) return CHAPTERS[m[1]] ?? `Ch. ${m[1]}`;
  if (name.startsWith("rig_")) return withRig ? "Hardware loop (the rig)" : null;
  return "Live sessions";
}

/** Fills select (keeping its first, empty option) from presets; withRig: the server has a rig. */
export function fillPresetMenu(select, presets, withRig) {
  const groups = new Map();
  for (const p of presets.filter((q) => !q.error)) {
    const g = groupOf(p.name, withRig);
    if (!g) continue;
    if (!groups.has(g)) groups.set(g, Object.assign(document.createElement("optgroup"), { label: g }));
    const title = p.title || p.name;
    const short = title.length > 70 ? `${title.slice(0, 69)}…` : title;
    for (const r of p.runs) {
      const o = new Option(p.runs.length > 1 ? `${short} · ${r}` : short, JSON.stringify([p.name, r]));
      o.title = `${p.name} · ${r}: ${title}`;
      groups.get(g).append(o);
    }
  }
  const order = [...Object.values(CHAPTERS), "Live sessions", "Hardware loop (the rig)"];
  const sorted = [...groups.entries()].sort(([a], [b]) => order.indexOf(a) - order.indexOf(b));
  select.replaceChildren(select.options[0] ?? new Option("—", ""), ...sorted.map(([, g]) => g));
}
