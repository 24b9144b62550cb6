// The first-visit orientation panel (index.html #orientation): what the system is and
// what to try first. Shown until "got it" (remembered in localStorage); the header's "?"
// shows or hides it again.

const KEY = "flexlab.orientation.seen";

export function setUpOrientation(panel, close, help) {
  let seen = false;
  try { seen = localStorage.getItem(KEY) === "1"; } catch { /* storage off: show it */ }
  panel.hidden = seen;
  close.addEventListener("click", () => {
    panel.hidden = true;
    try { localStorage.setItem(KEY, "1"); } catch { /* not remembered */ }
  });
  help.addEventListener("click", () => { panel.hidden = !panel.hidden; });
}
