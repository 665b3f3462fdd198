// Keyboard shortcuts. Plain keys act only when no text field has the focus, so typing a name
// never triggers a tool; Ctrl/Cmd combinations (undo, redo, save) work everywhere but in text
// fields keep their native meaning for undo/redo.

// Inputs a key press does not type into: after a click on the legend's checkboxes or a
// button, the shortcuts (and Ctrl+Z) must still work; they were all swallowed.
const NOT_TEXT = new Set(["checkbox", "radio", "button", "submit", "reset", "file", "color", "range", "image"]);

function typing(target) {
  const tag = target?.tagName;
  if (tag === "INPUT") return !NOT_TEXT.has(target.type);
  return tag === "TEXTAREA" || tag === "SELECT" || target?.isContentEditable;
}

export function installKeyboard(app) {
  document.addEventListener("keydown", (e) => {
    const mod = e.ctrlKey || e.metaKey;
    const key = e.key.toLowerCase();
    if (mod && key === "s") {
      e.preventDefault();
      app.session.save();
      return;
    }
    if (typing(e.target)) {
      if (e.key === "Escape") e.target.blur();
      return;
    }
    if (mod && key === "z") {
      e.preventDefault();
      if (e.shiftKey) app.timed("redo", () => app.history.redo(), { originalEvent: e });
      else app.timed("undo", () => app.history.undo(), { originalEvent: e });
      return;
    }
    if (mod && key === "y") {
      e.preventDefault();
      app.timed("redo", () => app.history.redo(), { originalEvent: e });
      return;
    }
    if (mod || e.altKey) {
      if (e.altKey && key === "n") app.session.confirmDiscard() && app.newMission();
      return;
    }
    const sel = app.ui.selected;
    switch (e.key) {
      case "Escape":
        app.features.stopEdit();
        app.tools.set("select");
        app.map.closePopup();
        app.selection.clear();
        return;
      case "Delete":
      case "Backspace":
        if (app.selection.size) {
          e.preventDefault();
          app.deleteMarked();
        } else if (sel) {
          e.preventDefault();
          app.deleteWaypoint(sel.r, sel.i);
        }
        return;
      case "[":
      case "]": {
        const n = app.route?.waypoints.length ?? 0;
        if (!n) return;
        const i = sel ? sel.i + (e.key === "]" ? 1 : -1) : 0;
        app.select(app.ui.active, Math.max(0, Math.min(n - 1, i)), { pan: true });
        return;
      }
      case "?":
        document.getElementById("help").showModal();
        return;
      default:
        break;
    }
    if (/^[1-7]$/.test(e.key)) {
      app.showTab(["mission", "waypoints", "checks", "run", "files", "analysis", "plan"][Number(e.key) - 1]);
      return;
    }
    if (key === "r") {
      const n = app.history.mission.routes.length;
      if (n) app.setActive((app.ui.active + 1) % n);
      return;
    }
    if (key === "b") return app.addRoute();
    if (key === "f") return app.fit();
    if (key === "w") return app.legend.toggleWorld();
    const tool = app.tools.byKey(key);
    if (tool) app.tools.set(tool.id);
  });
}
