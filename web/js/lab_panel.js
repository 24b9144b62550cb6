// The lab panel: pick a lab sheet (GET /api/labs), read its text, watch its tasks tick
// as the session's steps (or the cable robot's laps) meet them (status.lab: the server
// checks each step and lap report against the sheet's conditions, server/lab_sheet.h). Picking a sheet moves the session
// to the sheet's preset first if it runs another one, then sends {"cmd": "lab"}.
import { labList, labSheet } from "./protocol.js";
import { controllerSummary } from "./step_table.js";

export class LabPanel {
  /** root: the panel's fieldset; send(cmd) → Promise (the session's command); status() → the last status. */
  constructor(root, send, status) {
    this.root = root;
    this.send = send;
    this.status = status;
    this.select = root.querySelector("select");
    this.title = root.querySelector(".lab-title");
    this.text = root.querySelector(".lab-text");
    this.tasks = root.querySelector(".lab-tasks");
    this.reply = root.querySelector(".reply");
    this.shown = "";
    this.select.addEventListener("change", () => this.pick(this.select.value));
  }

  async fill() {
    const labs = await labList();
    this.select.replaceChildren(new Option("— none —", ""), ...labs.map((l) => new Option(l.title, l.name)));
  }

  async pick(name) {
    this.reply.textContent = "…";
    try {
      if (name) {
        const sheet = await labSheet(name);
        if (this.status()?.preset !== sheet.preset) await this.send({ cmd: "preset", name: sheet.preset });
        this.title.textContent = sheet.title;
        this.text.textContent = sheet.text.replace(/\*\*/g, "");  // plain text: the Markdown's emphasis dropped
      } else {
        this.title.textContent = "";
        this.text.textContent = "";
      }
      await this.send({ cmd: "lab", name: name || null });
      this.reply.textContent = "";
    } catch (e) {
      this.reply.textContent = `${e.field ? `${e.field}: ` : ""}${e.detail ?? e.message}`;
    }
  }

  /** status.lab: the tasks, ticked where met (and by which step and design). */
  show(lab) {
    const key = JSON.stringify(lab ?? null);
    if (key === this.shown) return;
    this.shown = key;
    if (!lab) {
      this.tasks.replaceChildren();
      if (this.select.value) this.select.value = "";
      return;
    }
    if (this.select.value !== lab.name) this.select.value = lab.name;
    this.tasks.replaceChildren(...lab.tasks.map((t) => {
      const li = document.createElement("li");
      li.dataset.task = t.id;
      li.className = t.met ? "met" : "";
      li.textContent = `${t.met ? "✓" : "○"} ${t.text}` +
        (t.met ? ` — met by ${t.by.lap !== undefined ? `lap ${t.by.lap}` : `step ${t.by.step}`} (${controllerSummary(t.by.controller)})` : "");
      return li;
    }));
  }
}
