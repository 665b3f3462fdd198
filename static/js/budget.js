// The time estimate against the budget, always in the top bar (not only in the Checks tab):
// the primary route driven to the end, from home, with pauses and scans, as the estimate
// computes it, red when it is over the budget.

import { fmtDuration } from "./dom.js";
import { missionRobot, routeEstimate } from "./estimate.js";

const cache = new WeakMap(); // primary route snapshot -> {key, time_s}

export class BudgetChip {
  constructor(el) {
    this.el = el;
  }

  /** Show the estimate of mission's primary route (robotDefaults: /api/config "robot"). */
  update(mission, robotDefaults, serverTotalS) {
    const budget = mission?.settings?.time_budget_s ?? 3600;
    const route = mission?.routes?.[0];
    const robot = missionRobot(robotDefaults, mission);
    let time;
    if (route?.waypoints.length && robot) {
      const key = `${JSON.stringify(robot)}|${mission.origin.lat},${mission.origin.lon}`;
      let hit = cache.get(route);
      if (!hit || hit.key !== key) {
        hit = { key, time_s: routeEstimate(route, robot, mission.origin).time_s };
        cache.set(route, hit);
      }
      time = hit.time_s;
    } else {
      time = route?.waypoints.length ? serverTotalS : 0;
    }
    const over = Number.isFinite(time) && time > budget;
    const text = `⏱ ${Number.isFinite(time) ? fmtDuration(time) : "…"} / ${fmtDuration(budget)}`;
    if (this.el.textContent !== text) this.el.textContent = text;
    this.el.classList.toggle("over", over);
    this.el.title = over
      ? `The primary route's estimate is ${fmtDuration(time - budget)} over the time budget (Checks tab for every route)`
      : "The primary route's time estimate (from home, with pauses and scans) against the mission's time budget";
  }
}
