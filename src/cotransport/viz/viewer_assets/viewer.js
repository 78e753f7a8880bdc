/* cotransport view: replays a run from its trace (inlined as JSON in this page).
 *
 * The world is drawn as in snapshots.png: what the planner knows solid (known obstacles,
 * gray cells, its estimate of the truck and the robots), the ground truth faint (every
 * obstacle, the true truck and robots where the estimate is off). Between two cycles the
 * estimate is carried along by the true motion sampled in the trace (truth.motion), as
 * cotransport.viz.layout.poses_at does for the figures. No network, no libraries.
 */
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("cotransport-data").textContent);
  const M = D.meta, R = D.records, DER = D.derived, LOOKUP = D.instance_tasks;
  const NS = "http://www.w3.org/2000/svg";
  const W = M.world[0], H = M.world[1];
  const $ = (id) => document.getElementById(id);

  // --- small helpers ----------------------------------------------------------------------
  function el(tag, attrs, parent, text) {
    const e = document.createElementNS(NS, tag);
    for (const k in attrs || {}) if (attrs[k] !== undefined && attrs[k] !== null) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  function h(tag, attrs, parent, text) {
    const e = document.createElement(tag);
    for (const k in attrs || {}) if (attrs[k] !== undefined && attrs[k] !== null) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  const X = (x) => x, Y = (y) => H - y;  // world (y up) to SVG (y down)
  const pts = (ring) => ring.map((p) => X(p[0]).toFixed(3) + "," + Y(p[1]).toFixed(3)).join(" ");
  const fmt = (v, d) => (v === null || v === undefined ? "-" : Number(v).toFixed(d === undefined ? 2 : d));
  const colourOf = (task) => (task && M.colours[task]) || "#777777";
  const taskOf = (iid) => (iid === null || iid === undefined ? null : (LOOKUP[iid] || "?"));
  const statusName = (s) => M.status_names[s] || s;
  // An instance's id with the scenario's name of the obstacle it is about (`d-ob4 [L]`).
  const instName = (k, iid) => ((DER[k] || {}).inst_names || {})[iid] || iid;
  function rectRing(pose, size) {
    const c = Math.cos(pose[2]), s = Math.sin(pose[2]), hx = size[0] / 2, hy = size[1] / 2;
    return [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]].map(
      (q) => [pose[0] + c * q[0] - s * q[1], pose[1] + s * q[0] + c * q[1]]);
  }
  function sectorRing(apex, radius, angleDeg, n) {
    n = n || 16;
    const half = angleDeg * Math.PI / 360, out = [[apex[0], apex[1]]];
    for (let k = 0; k <= n; k++) {
      const a = apex[2] - half + 2 * half * k / n;
      out.push([apex[0] + radius * Math.cos(a), apex[1] + radius * Math.sin(a)]);
    }
    return out;
  }
  const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1]);

  // --- poses within a cycle (layout.poses_at) ----------------------------------------------
  function lerpPose(track, dt, tau) {
    const u = dt > 0 ? Math.max(0, tau / dt) : 0;
    const k = Math.min(Math.floor(u), track.length - 1);
    if (k >= track.length - 1) return track[track.length - 1].slice(0, 3);
    const f = u - k, a = track[k], b = track[k + 1];
    const dth = ((b[2] - a[2] + Math.PI) % (2 * Math.PI) + 2 * Math.PI) % (2 * Math.PI) - Math.PI;
    return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * dth];
  }
  const carried = (est, start, now) => [est[0] + now[0] - start[0], est[1] + now[1] - start[1],
    est[2] + now[2] - start[2]];
  function posesAt(rec, tau) {
    const truth = rec.truth || {};
    const motion = tau > 0 ? truth.motion : null;
    // The first object (records list every object under `objects`, trace format 6).
    let obj = rec.objects[0].pose.slice(0, 3);
    const truePose = (truth.object_poses || [])[0];
    let trueObj = truePose ? truePose.slice(0, 3) : null;
    const robots = {}, trueRobots = {}, boxes = {};
    for (const r of rec.robots || []) robots[r.id] = r.pose.slice(0, 3);
    for (const r of truth.robots || []) trueRobots[r.id] = r.pose.slice(0, 3);
    if (motion) {
      const dt = motion.dt;
      const track = (motion.objects || [])[0];
      if (track && track.length) {
        const now = lerpPose(track, dt, tau);
        obj = carried(obj, track[0], now);
        trueObj = now;
      }
      (truth.robots || []).forEach((r, i) => {
        const track = (motion.robots || [])[i];
        if (!track || !track.length) return;
        const now = lerpPose(track, dt, tau);
        if (robots[r.id]) robots[r.id] = carried(robots[r.id], track[0], now);
        trueRobots[r.id] = now;
      });
      for (const bid in motion.boxes || {}) {
        const track = motion.boxes[bid], now = lerpPose(track, dt, tau), s = track[0];
        boxes[bid] = [now[0] - s[0], now[1] - s[1], now[2] - s[2], s[0], s[1]];
      }
    }
    return { obj, trueObj, robots, trueRobots, boxes };
  }
  function movedRing(ring, mv) {
    if (!mv) return ring;
    const [dx, dy, dth, cx, cy] = mv, c = Math.cos(dth), s = Math.sin(dth);
    return ring.map((p) => [cx + c * (p[0] - cx) - s * (p[1] - cy) + dx,
      cy + s * (p[0] - cx) + c * (p[1] - cy) + dy]);
  }

  // --- the timeline: one frame per pose sample ----------------------------------------------
  const frames = [];   // {k, tau}
  const firstFrame = [];  // record index -> its first frame
  R.forEach((rec, k) => {
    firstFrame.push(frames.length);
    const m = (rec.truth || {}).motion;
    const last = k === R.length - 1;
    const span = !last ? R[k + 1].t - rec.t : (m ? (m.objects[0].length - 1) * m.dt : 0);
    const n = m && m.dt > 0 ? Math.max(1, Math.round(span / m.dt)) : 1;
    for (let j = 0; j < n; j++) frames.push({ k, tau: j * span / n });
    if (last && m && span > 0) frames.push({ k, tau: span });
  });
  function frameAt(k, tau) {
    let f = firstFrame[k];
    while (f + 1 < frames.length && frames[f + 1].k === k && frames[f + 1].tau <= tau + 1e-9) f++;
    return f;
  }

  // --- state -----------------------------------------------------------------------------
  const state = { k: -1, tau: 0, frame: 0, playing: false, hlRobot: null, hlInst: null,
    view: null, pair: null };
  const svg = $("world");

  // --- the static part of a cycle (redrawn when the cycle changes) --------------------------
  const layers = {};
  function layer(name) { layers[name] = el("g", { id: "layer-" + name }, svg); return layers[name]; }
  function setupWorld() {
    svg.innerHTML = "";
    // The panel keeps the world's proportions whatever is shown in it (a zoom, the
    // activity region): the view is fitted inside, not the panel to the view.
    svg.style.aspectRatio = W + " / " + H;
    svg.setAttribute("preserveAspectRatio", "xMidYMid meet");
    ["border", "cells", "truth", "known", "path", "targets", "sensors", "truck", "assign",
      "robots", "labels"].forEach(layer);
    el("rect", { x: 0, y: 0, width: W, height: H, fill: "none", stroke: "#000",
      "stroke-width": 1.6, class: "nss" }, layers.border);
  }
  function clear(g) { while (g.firstChild) g.removeChild(g.firstChild); }

  function drawCycle(k) {
    const rec = R[k], der = DER[k];
    ["cells", "known", "targets", "sensors", "labels"].forEach((n) => clear(layers[n]));
    // Gray cells: the area that needs searching.
    const c = M.cell / 2;
    for (const p of rec.gray_cells || []) {
      el("rect", { x: X(p[0] - c), y: Y(p[1] + c), width: 2 * c, height: 2 * c, fill: M.colour.gray,
        "fill-opacity": 0.55, stroke: "#fff", "stroke-width": 0.4, class: "nss" }, layers.cells);
    }
    // The planner's map.
    for (const ob of rec.known_obstacles || []) {
      const col = ob.removable ? M.colour.removable : M.colour.fixed;
      const g = el("g", { "data-obstacle": ob.id }, layers.known);
      el("polygon", { points: pts(ob.polygon), fill: col, "fill-opacity": 0.85, stroke: "#000",
        "stroke-width": 0.8, class: "nss" }, g);
      if (ob.removable) el("polygon", { points: pts(ob.polygon), fill: "url(#hatch)", stroke: "none" }, g);
      el("title", {}, g, (der.labels[ob.id] || [ob.id])[0] + (ob.removable ? ": removable" : ": unremovable")
        + (ob.robot ? " (stands for " + ob.robot + ", not heard)" : ""));
    }
    for (const ob of rec.known_obstacles || []) {
      const lab = der.labels[ob.id];
      if (!lab) continue;
      el("text", { x: X(lab[1]), y: Y(lab[2]), "font-size": M.label_font, "text-anchor": "middle",
        "dominant-baseline": "central", fill: ob.removable ? M.colour.removable : M.colour.fixed,
        class: "obstacle-label" }, layers.labels, lab[0]);
    }
    // Instance targets; a line from each assigned robot (drawn in drawMoving).
    for (const inst of rec.instances || []) {
      const t = inst.target, col = colourOf(inst.task), r = M.robot_radius * 0.45;
      const g = el("g", { "data-inst": inst.id, class: "target" }, layers.targets);
      el("path", { d: "M" + X(t[0] - r) + "," + Y(t[1]) + "L" + X(t[0]) + "," + Y(t[1] + r) + "L" +
        X(t[0] + r) + "," + Y(t[1]) + "L" + X(t[0]) + "," + Y(t[1] - r) + "Z",
      fill: inst.required ? col : "#fff", "fill-opacity": inst.required ? 0.8 : 0.6, stroke: col,
      "stroke-width": 1, class: "nss target-mark" }, g);
      el("title", {}, g, inst.id + " (" + inst.task + ", " + inst.ability + ", P=" + inst.priority +
        (inst.required ? ", required" : ", optional") + ") -> " + (inst.assigned || "unassigned"));
      g.addEventListener("mouseenter", () => hover(null, inst.id));
      g.addEventListener("mouseleave", () => hover(null, null));
    }
    // Each robot's last shot: its sector coloured by the sensing task that aimed it.
    for (const rob of rec.robots || []) {
      const sensor = rob.sensor;
      if (!sensor || !sensor.apex) continue;
      const aimed = der.shot_task[rob.id];
      const col = aimed ? colourOf(aimed) : M.colour.no_sensing;
      const g = el("g", { "data-robot": rob.id, class: "sector" }, layers.sensors);
      for (const ring of sensor.visible || []) {
        el("polygon", { points: pts(ring), fill: col, "fill-opacity": 0.28, stroke: "none" }, g);
      }
      el("polygon", { points: pts(sectorRing(sensor.apex, M.sensor_range, M.sensor_angle)), fill: "none",
        stroke: col, "stroke-opacity": 0.8, "stroke-width": 0.8, class: "nss" }, g);
    }
  }

  // --- the moving part (every frame) --------------------------------------------------------
  function drawMoving(k, tau) {
    const rec = R[k], ps = posesAt(rec, tau);
    ["truth", "path", "truck", "assign", "robots"].forEach((n) => clear(layers[n]));
    // Ground truth: every obstacle, faint and dashed (boxes move with the samples).
    const truthObs = (rec.truth && rec.truth.obstacles) || M.obstacles || [];
    for (const ob of truthObs) {
      el("polygon", { points: pts(movedRing(ob.polygon, ps.boxes[ob.id])), fill: M.colour.truth,
        "fill-opacity": 0.6, stroke: "#8c8c8c", "stroke-dasharray": "4 3", "stroke-width": 0.8,
        class: "nss truth-obstacle", "data-truth": ob.id }, layers.truth);
    }
    // The object's path so far, the subgoals, the goal.
    const path = [];
    for (let i = 0; i <= k; i++) path.push(R[i].objects[0].pose);
    if (tau > 0) path.push(ps.obj);
    if (path.length > 1) {
      el("polyline", { points: pts(path), fill: "none", stroke: "#000", "stroke-width": 1,
        class: "nss" }, layers.path);
    }
    const sub = rec.objects[0].subgoals || [];
    if (sub.length) {
      el("polyline", { points: pts([ps.obj].concat(sub)), fill: "none", stroke: "#000",
        "stroke-width": 0.9, "stroke-dasharray": "5 3", class: "nss" }, layers.path);
      const s = M.robot_radius * 0.35;
      for (const q of sub.slice(0, -1)) {
        el("path", { d: "M" + (X(q[0]) - s) + "," + (Y(q[1]) - s) + "l" + 2 * s + "," + 2 * s + "M" +
          (X(q[0]) - s) + "," + (Y(q[1]) + s) + "l" + 2 * s + "," + -2 * s, stroke: "#000",
        "stroke-width": 1.2, class: "nss" }, layers.path);
      }
    }
    if (M.goal) {
      el("circle", { cx: X(M.goal[0]), cy: Y(M.goal[1]), r: M.goal_tolerance, fill: "none", stroke: "#000",
        "stroke-width": 1.3, class: "nss" }, layers.path);
      el("circle", { cx: X(M.goal[0]), cy: Y(M.goal[1]), r: M.goal_tolerance / 5, fill: "#000" }, layers.path);
    }
    // The truck: the planner's estimate; the true one faint where they differ.
    if (ps.trueObj && dist(ps.trueObj, ps.obj) > M.truth_apart) {
      el("polygon", { points: pts(rectRing(ps.trueObj, M.object_size)), fill: "none", stroke: "#6b6b6b",
        "stroke-dasharray": "2 2", "stroke-width": 1, class: "nss", id: "true-truck" }, layers.truck);
    }
    el("polygon", { points: pts(rectRing(ps.obj, M.object_size)), fill: M.colour.object, stroke: "#000",
      "stroke-width": 1, class: "nss", id: "truck" }, layers.truck);
    // The other objects (a scenario with several): each truck where the planner believes
    // it at the record, its subgoals and its goal.
    rec.objects.slice(1).forEach((o, i) => {
      const spec = (M.objects || [])[i + 1] || {};
      const size = spec.size || M.object_size;
      const sg = o.subgoals || [];
      if (sg.length) {
        el("polyline", { points: pts([o.pose].concat(sg)), fill: "none", stroke: "#000",
          "stroke-width": 0.9, "stroke-dasharray": "5 3", class: "nss" }, layers.path);
      }
      if (spec.goal) {
        el("circle", { cx: X(spec.goal[0]), cy: Y(spec.goal[1]), r: M.goal_tolerance, fill: "none",
          stroke: "#000", "stroke-width": 1.3, class: "nss" }, layers.path);
      }
      el("polygon", { points: pts(rectRing(o.pose, size)), fill: M.colour.object, stroke: "#000",
        "stroke-width": 1, class: "nss", "data-object": o.name }, layers.truck);
    });
    // Robots: body coloured by the acting task; lines to the instances they were given.
    const targets = {};
    for (const inst of rec.instances || []) targets[inst.id] = inst;
    for (const rob of rec.robots || []) {
      const p = ps.robots[rob.id] || rob.pose;
      const senseTask = taskOf(rob.sense), actTask = rob.act !== null && rob.act !== undefined
        ? (rob.task || taskOf(rob.act)) : null;
      for (const iid of new Set([rob.sense, rob.act])) {
        const inst = targets[iid];
        if (!inst) continue;
        el("line", { x1: X(p[0]), y1: Y(p[1]), x2: X(inst.target[0]), y2: Y(inst.target[1]),
          stroke: colourOf(inst.task), "stroke-width": 1.2, "stroke-dasharray": "1 3",
          class: "nss assign", "data-robot": rob.id, "data-inst": inst.id }, layers.assign);
      }
      const tp = ps.trueRobots[rob.id];
      if (tp && dist(tp, p) > M.truth_apart) {
        el("circle", { cx: X(tp[0]), cy: Y(tp[1]), r: M.robot_radius, fill: "none", stroke: "#6b6b6b",
          "stroke-dasharray": "2 2", "stroke-width": 1, class: "nss true-robot", "data-robot": rob.id },
        layers.robots);
      }
      const grasping = rob.grasping !== null && rob.grasping !== undefined;
      const apart = actTask === "handle" && !grasping;
      const g = el("g", { class: "robot", "data-robot": rob.id, id: "robot-" + rob.id }, layers.robots);
      el("circle", { cx: X(p[0]), cy: Y(p[1]), r: M.robot_radius, class: "body nss",
        fill: actTask ? colourOf(actTask) : M.colour.idle, "fill-opacity": apart ? 0.55 : 1,
        stroke: rob.heard === false ? "#b00020" : "#000", "stroke-width": grasping ? 2.4 : 1,
        "stroke-dasharray": apart ? "3 2" : (rob.heard === false ? "1 2" : null) }, g);
      el("text", { x: X(p[0]), y: Y(p[1]), "font-size": M.robot_radius * 1.05, "text-anchor": "middle",
        "dominant-baseline": "central", "font-weight": 700, fill: actTask ? "#fff" : "#000" }, g,
      rob.id.replace(/\D/g, "") || rob.id.slice(0, 2));
      el("title", {}, g, rob.id + ": acting " + (rob.act || "-") + (actTask ? " (" + actTask + ")" : "") +
        ", sensing " + (rob.sense || "-") + (senseTask ? " (" + senseTask + ")" : "") +
        (grasping ? ", grasping at " + rob.grasping : "") + (rob.free ? ", free" : ", bound") +
        (rob.heard === false ? ", NOT heard this cycle" : ""));
      g.addEventListener("mouseenter", () => hover(rob.id, null));
      g.addEventListener("mouseleave", () => hover(null, null));
    }
    applyHighlight();
  }

  // --- the panels (when the cycle changes) -------------------------------------------------
  function td(tr, text, attrs) { return h("td", attrs, tr, text); }
  function drawPanels(k) {
    const rec = R[k], der = DER[k];
    const first = rec.objects[0];
    const st = first.status;
    const badge = $("status");
    badge.textContent = st;
    badge.style.background = M.status_colours[st] || "#8dd3c7";
    $("status-name").textContent = statusName(st);
    $("why").textContent = first.why ? "why: " + (der.why || first.why) :
      (first.why === "" ? (st === "move" ? "nothing keeps it still" : "") : "(this trace does not record why)");
    const truth = rec.truth || {};
    const op = first.pose, tp = (truth.object_poses || [])[0];
    let poseText = "estimate (" + fmt(op[0]) + ", " + fmt(op[1]) + ") m, " + fmt(op[2] * 180 / Math.PI, 1) + " deg";
    if (tp) poseText += "; true (" + fmt(tp[0]) + ", " + fmt(tp[1]) +
      "), off by " + fmt(100 * dist(op, tp), 1) + " cm";
    poseText += "; holders: " + ((first.holders || []).join(", ") || "none");
    $("object-pose").textContent = poseText;

    // N_min per task and the relaxed levels.
    const levels = $("levels").tBodies[0];
    levels.innerHTML = "";
    const prio = Object.assign({}, M.priorities, rec.priority || {});
    const relaxed = new Set(rec.relaxed || []);
    // A light trace keeps only the instances named or assigned, and each task's counts.
    const counts = rec.instance_counts || null;
    const tasks = M.tasks.filter((t) => t in (rec.n_min || {}) || t in (counts || {}) ||
      (rec.instances || []).some((i) => i.task === t));
    for (const task of tasks) {
      const mine = (rec.instances || []).filter((i) => i.task === task);
      const req = mine.filter((i) => i.required);
      const tr = h("tr", { "data-task": task }, levels);
      const c0 = td(tr, "");
      h("span", { class: "swatch", style: "background:" + colourOf(task) }, c0);
      c0.appendChild(document.createTextNode(task));
      td(tr, prio[task] !== undefined ? String(prio[task]) : "?");
      const n = (rec.n_min || {})[task];
      td(tr, n === undefined ? "-" : String(n));
      td(tr, String(counts ? (counts[task] || [0, 0])[1] : req.length));
      td(tr, String(req.filter((i) => i.assigned).length));
      if (relaxed.has(task)) td(tr, "relaxed", { class: "relaxed" });
      else td(tr, n ? "kept" : "none (N_min 0)", { class: n ? "" : "muted" });
    }
    const relaxedLevels = [...new Set([...relaxed].map((t) => prio[t]))].sort((a, b) => b - a);
    const wall = rec.wall || {};
    $("solver").innerHTML = "";
    const sp = $("solver");
    sp.appendChild(document.createTextNode("relaxed levels: "));
    h("b", { id: "relaxed-levels" }, sp, relaxedLevels.length ? relaxedLevels.map((p) => "P=" + p + " (" +
      [...relaxed].filter((t) => prio[t] === p).join(", ") + ")").join(", ") : "none");
    sp.appendChild(document.createTextNode("; PI = "));
    h("b", { id: "objective" }, sp, fmt(rec.objective, 3));
    sp.appendChild(document.createTextNode("; solver: "));
    h("b", { id: "solver-status" }, sp, (rec.solver || {}).status || "?");
    sp.appendChild(document.createTextNode(" in " + (wall.solver_time_s !== undefined ?
      fmt(1000 * wall.solver_time_s, 1) + " ms" : "?") + "; planning " + (wall.planning_time_s !== undefined ?
      fmt(1000 * wall.planning_time_s, 1) + " ms" : "?") + " (wall clock)"));

    drawMatrix(rec);
    drawPair(rec);

    // Instances.
    const ib = $("instances").tBodies[0];
    ib.innerHTML = "";
    for (const inst of rec.instances || []) {
      const tr = h("tr", { "data-inst": inst.id, "data-robot": inst.assigned || null }, ib);
      const c0 = td(tr, "");
      h("span", { class: "swatch", style: "background:" + colourOf(inst.task) }, c0);
      c0.appendChild(document.createTextNode(instName(k, inst.id)));
      td(tr, inst.task);
      td(tr, inst.ability);
      td(tr, String(inst.priority));
      td(tr, inst.required ? "yes" : "no");
      td(tr, "(" + fmt(inst.target[0]) + ", " + fmt(inst.target[1]) + ")");
      td(tr, inst.assigned || "-", { class: inst.assigned ? "assigned" : "muted" });
      tr.addEventListener("mouseenter", () => hover(null, inst.id));
      tr.addEventListener("mouseleave", () => hover(null, null));
    }

    // Robots.
    const rb = $("robots").tBodies[0];
    rb.innerHTML = "";
    const trueRobots = {};
    for (const r of truth.robots || []) trueRobots[r.id] = r;
    for (const rob of rec.robots || []) {
      const tr = h("tr", { "data-robot": rob.id }, rb);
      const actTask = rob.act ? (rob.task || taskOf(rob.act)) : null;
      const c0 = td(tr, "");
      h("span", { class: "swatch", style: "background:" + (actTask ? colourOf(actTask) : "#fff") + ";border:1px solid #000" }, c0);
      c0.appendChild(document.createTextNode(rob.id));
      td(tr, rob.free ? "free" : "bound");
      td(tr, rob.sense ? instName(k, rob.sense) + " (" + taskOf(rob.sense) + ")" : "-");
      td(tr, rob.act ? instName(k, rob.act) + " (" + actTask + ")" : "-");
      td(tr, rob.grasping === null || rob.grasping === undefined ? "-" : String(rob.grasping));
      td(tr, rob.heard === false ? "no" : "yes", { class: rob.heard === false ? "relaxed" : "" });
      const t = trueRobots[rob.id];
      td(tr, t ? fmt(100 * dist(rob.pose, t.pose), 1) + " cm" + (t.broken ? ", broken" : "") : "-");
      tr.addEventListener("mouseenter", () => hover(rob.id, null));
      tr.addEventListener("mouseleave", () => hover(null, null));
    }

    // Events and faults.
    const ev = $("events");
    ev.innerHTML = "";
    for (const e of der.events || rec.events || []) h("li", {}, ev, e);
    const fl = $("faults");
    fl.innerHTML = "";
    for (const e of rec.faults || []) h("li", {}, fl, e);
  }

  // The weight matrix: rows the instances, columns the free robots, a heat map. From trace
  // format 4 the weights are sparse, {instance: {robot: w}} for the pairs the assignment
  // considered only: a pair not stored is a blank cell (docs/trace.md).
  function heat(u) {  // a perceptual sequential ramp (light yellow to dark blue)
    const stops = [[255, 255, 217], [199, 233, 180], [65, 182, 196], [34, 94, 168], [8, 29, 88]];
    u = Math.max(0, Math.min(1, u)) * (stops.length - 1);
    const i = Math.min(Math.floor(u), stops.length - 2), f = u - i;
    const c = stops[i].map((v, j) => Math.round(v + f * (stops[i + 1][j] - v)));
    return { bg: "rgb(" + c.join(",") + ")", fg: (0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]) > 140 ? "#111" : "#fff" };
  }
  function drawMatrix(rec) {
    const tbl = $("matrix");
    tbl.innerHTML = "";
    const insts = rec.instances || [];
    const weights = rec.weights || {};
    const free = (rec.robots || []).filter((r) => r.free).map((r) => r.id);
    for (const iid in weights) for (const rid in weights[iid]) if (!free.includes(rid)) free.push(rid);
    // Colour by rank within the cycle: one large weight (a required instance's C_lack)
    // must not wash out the order among the others; the numbers give the values.
    const all = [];
    for (const iid in weights) for (const rid in weights[iid]) {
      const v = weights[iid][rid];
      if (Number.isFinite(v)) all.push(v);
    }
    all.sort((a, b) => a - b);
    const lo = all.length ? all[0] : 0, hi = all.length ? all[all.length - 1] : 0;
    const rank = (v) => {  // mid-rank of v in [0, 1]
      if (all.length < 2) return 0.5;
      let a = 0, b = all.length;
      while (a < b) { const m = (a + b) >> 1; if (all[m] < v) a = m + 1; else b = m; }
      let c = a;
      while (c < all.length && all[c] === v) c++;
      return ((a + c - 1) / 2) / (all.length - 1);
    };
    const thead = h("thead", {}, tbl), hr = h("tr", {}, thead);
    h("th", {}, hr, "instance \\ robot");
    for (const rid of free) {
      const th = h("th", { "data-robot": rid, class: "robot-col" }, hr, rid);
      th.addEventListener("mouseenter", () => hover(rid, null));
      th.addEventListener("mouseleave", () => hover(null, null));
    }
    const tb = h("tbody", {}, tbl);
    for (const inst of insts) {
      const tr = h("tr", { "data-inst": inst.id }, tb);
      const th = h("th", { class: "inst", "data-inst": inst.id }, tr);
      h("span", { class: "swatch", style: "background:" + colourOf(inst.task) }, th);
      th.appendChild(document.createTextNode(instName(state.k, inst.id) + (inst.required ? " *" : "")));
      th.addEventListener("mouseenter", () => hover(null, inst.id));
      th.addEventListener("mouseleave", () => hover(null, null));
      for (const rid of free) {
        const v = (weights[inst.id] || {})[rid];
        const chosen = inst.assigned === rid;
        const picked = state.pair && state.pair[0] === inst.id && state.pair[1] === rid;
        const cell = h("td", { class: "w" + (chosen ? " chosen" : "") + (picked ? " picked" : ""),
          "data-inst": inst.id, "data-robot": rid,
          title: inst.id + " x " + rid + ": w = " + fmt(v, 3) + (chosen ? " (chosen)" : "") }, tr,
        v === undefined ? "" : fmt(v, 1));
        if (v !== undefined && Number.isFinite(v)) {
          const c = heat(rank(v));
          cell.style.background = c.bg;
          cell.style.color = c.fg;
        }
        cell.addEventListener("mouseenter", () => hover(rid, inst.id));
        cell.addEventListener("mouseleave", () => hover(null, null));
        cell.addEventListener("click", () => pick(inst.id, rid));
      }
    }
    const bound = (rec.robots || []).filter((r) => !r.free).map((r) => r.id + (r.act ? " (" + r.act + ")" : ""));
    const blanks = insts.length * free.length - all.length;
    const pairs = M.detail === "light" ? "A light trace records no weights: the instances " +
      "here are those a robot names or that are assigned. " : (insts.length && free.length ?
      "w from " + fmt(lo, 1) + " to " +
      fmt(hi, 1) + "; colour: its rank in this cycle (light lowest, dark highest); * required. " +
      (blanks > 0 ? "Blank: a pair the assignment did not consider (" + blanks + " of " +
        insts.length * free.length + "; an optimal assignment needs none of them). " : "") :
      "no instance or no free robot this cycle. ");
    $("matrix-note").textContent = pairs +
      (bound.length ? "Not free (bound to an indefinite instance, or unheard): " + bound.join(", ") + "." : "");
  }


  // --- why this pair: the terms of w_ij, and PI had another robot taken the instance -------
  // PI = sum of w_ij over the assigned pairs (eq. (1); program.py). For the picked pair
  // (i, j) and each robot k with a recorded w_ik, the change of PI if k took i instead of
  // the robot a that did, everything else kept: w_ik - w_ia, less the weights of k's own
  // instances on the abilities i needs (k gives them up; a is then left without i). When
  // what k gave up fits the abilities a frees, the exchange (a takes it in turn) adds
  // their w on a, where the trace records them. Not re-solved, and the N_min rows are not
  // checked: a one-step change, not the best alternative (docs/trace.md).
  const SLOTS = { sense: ["sense"], act: ["act"], "sense+act": ["sense", "act"] };
  const slotsOf = (ability) => SLOTS[ability] || ["sense", "act"];
  function pick(iid, rid) {
    state.pair = [iid, rid];
    drawMatrix(R[state.k]);
    drawPair(R[state.k]);
    applyHighlight();
  }
  function alternatives(rec, inst) {
    const weights = rec.weights || {}, row = weights[inst.id] || {};
    const robots = {};
    for (const r of rec.robots || []) robots[r.id] = r;
    const byId = {};
    for (const i of rec.instances || []) byId[i.id] = i;
    const a = inst.assigned || null;
    const wa = a && row[a] !== undefined ? row[a] : 0;
    const need = slotsOf(inst.ability);
    const out = [];
    for (const k of Object.keys(row)) {
      if (k === a) { out.push({ robot: k, w: row[k], assigned: true, lost: [], drop: 0, exchange: null }); continue; }
      const rob = robots[k] || {};
      const mine = new Set();
      for (const slot of need) if (rob[slot] && rob[slot] !== inst.id) mine.add(rob[slot]);
      let lostW = 0, known = true;
      const lost = [...mine].map((x) => {
        const v = (weights[x] || {})[k];
        if (v === undefined) known = false; else lostW += v;
        return { id: x, w: v, required: !!(byId[x] || {}).required };
      });
      const drop = known ? row[k] - wa - lostW : null;
      // The exchange: a takes what k gave up (each on abilities that taking i frees on a).
      let exchange = null;
      if (drop !== null && a && lost.length) {
        const fits = lost.every((x) => byId[x.id] && slotsOf(byId[x.id].ability).every((sl) => need.includes(sl)));
        const back = lost.map((x) => (weights[x.id] || {})[a]);
        if (fits) exchange = back.every((v) => v !== undefined) ? drop + back.reduce((p, q) => p + q, 0) : "n/r";
      }
      out.push({ robot: k, w: row[k], assigned: false, lost, drop, exchange });
    }
    return { a, wa, rows: out };
  }
  function drawPair(rec) {
    const box = $("pair");
    box.innerHTML = "";
    if (M.detail === "light") { h("p", { class: "note" }, box, "A light trace records no weights and no terms."); return; }
    if (!state.pair) {
      h("p", { class: "note" }, box, "Click a weight in the matrix: its terms, and what PI would have been " +
        "had another robot taken that instance.");
      return;
    }
    const [iid, rid] = state.pair;
    const inst = (rec.instances || []).find((i) => i.id === iid);
    const w = ((rec.weights || {})[iid] || {})[rid];
    if (!inst || w === undefined) {
      h("p", { class: "note" }, box, iid + " x " + rid + ": no weight recorded in cycle " + rec.cycle +
        (inst ? " (a pair the assignment did not consider)" : " (no such instance this cycle)") + ". Click another.");
      return;
    }
    const k = state.k;
    const head = h("p", { id: "pair-head" }, box);
    h("b", {}, head, instName(k, iid));
    head.appendChild(document.createTextNode(" (" + inst.task + ", " + inst.ability + (inst.required ? ", required" : "") +
      ") by " + rid + ": w = " + fmt(w, 3) + (inst.assigned === rid ? ", chosen" :
      "; taken by " + (inst.assigned || "no robot"))));
    // The terms.
    const t = ((rec.terms || {})[iid] || {})[rid];
    if (!t) {
      h("p", { class: "note" }, box, "This trace records no terms (a trace before format 8).");
    } else {
      const tbl = h("table", { id: "pair-terms" }, box);
      const hr = h("tr", {}, h("thead", {}, tbl));
      h("th", {}, hr, "term"); h("th", {}, hr, "of eq. (1)"); h("th", { class: "num" }, hr, "value");
      h("th", {}, hr, "from");
      const tb = h("tbody", {}, tbl);
      const C = M.coefficients || {};
      const nFree = (rec.robots || []).filter((r) => r.free).length;
      const nMin = (rec.n_min || {})[inst.task];
      const surp = (C.C_surp || {})[inst.task], lack = (C.C_lack || {})[inst.task];
      let whyTask = "";
      if (C.C0 !== undefined && surp !== undefined && lack !== undefined && nMin !== undefined) {
        const isSurp = nFree > nMin, cnum = isSurp ? surp : lack;
        whyTask = "C0 = " + fmt(C.C0, 1) + "; C_num = " + (isSurp ? "C_surp" : "C_lack") + " = " + fmt(cnum, 1) +
          " (" + nFree + " free robots " + (isSurp ? ">" : "<=") + " N_min " + nMin + "); C_config-task = " +
          fmt(t.config_task / (C.C0 * cnum), 3);
      }
      let whyRob = "";
      const rob = (rec.robots || []).find((r) => r.id === rid);
      if (rob && C.C1) {
        const d = dist(rob.pose, inst.target);
        const alpha = d > 1e-6 ? -t.config_rob / (C.C1 * d) : 1;
        const occluded = C.alpha_occluded !== undefined && Math.abs(alpha - C.alpha_occluded) < Math.abs(alpha - 1);
        whyRob = "C1 = " + fmt(C.C1, 1) + "; d = " + fmt(d, 3) + " m (its pose to the target); alpha = " +
          fmt(alpha, 1) + (occluded ? " (occluded)" : " (clear)");
      }
      const rowT = (name, sym, v, from, id) => {
        const tr = h("tr", { "data-term": id || name }, tb);
        td(tr, name); td(tr, sym); td(tr, fmt(v, 3), { class: "num" }); td(tr, from, { class: "note" });
      };
      rowT("config_task", "C0 C_num C_config-task", t.config_task, whyTask);
      rowT("config_rob", "-C1 C_config-rob = -C1 alpha d", t.config_rob, whyRob);
      rowT("w", "sum", t.config_task + t.config_rob, "the recorded w = " + fmt(w, 3), "sum");
    }
    // Had another robot taken it.
    const alt = alternatives(rec, inst);
    const tbl = h("table", { id: "pair-alt" }, box);
    const hr = h("tr", {}, h("thead", {}, tbl));
    for (const [text, cls] of [["robot", ""], ["w", "num"], ["gives up (its w)", ""],
      ["PI change", "num"], ["exchange", "num"]]) h("th", { class: cls }, hr, text);
    const tb = h("tbody", {}, tbl);
    const alt_a = alt.a;
    for (const r of alt.rows) {
      const tr = h("tr", { "data-robot": r.robot, class: (r.robot === rid ? "me" : "") + (r.assigned ? " assigned" : "") }, tb);
      td(tr, r.robot + (r.assigned ? " (took it)" : ""));
      td(tr, fmt(r.w, 3), { class: "num" });
      td(tr, r.assigned ? "-" : (r.lost.length ? r.lost.map((x) => instName(k, x.id) + " (" +
        (x.w === undefined ? "not recorded" : fmt(x.w, 3)) + (x.required ? ", required" : "") + ")").join(", ") : "nothing"),
      { class: "lost" });
      const pos = (v) => (v !== null && v > 1e-9 ? " better" : "");
      td(tr, r.assigned ? "0" : (r.drop === null ? "?" : (r.drop > 0 ? "+" : "") + fmt(r.drop, 3)),
        { class: "num drop" + pos(r.drop) });
      const ex = r.exchange;
      td(tr, ex === null ? "-" : (ex === "n/r" ? "n/r" : (ex > 0 ? "+" : "") + fmt(ex, 3)),
        { class: "num exchange" + (ex === "n/r" ? "" : pos(ex)),
          title: ex === "n/r" ? "the trace records no weight of " + (alt_a || "") + " for what it would take" : null });
    }
    let sum = 0;
    for (const i of rec.instances || []) {
      const v = i.assigned ? ((rec.weights || {})[i.id] || {})[i.assigned] : undefined;
      if (v !== undefined) sum += v;
    }
    h("p", { class: "note", id: "pair-note" }, box, "PI = the sum of w over the assigned pairs (eq. (1)): " + fmt(sum, 3) +
      " from the recorded weights (the trace's PI: " + fmt(rec.objective, 3) + "). PI change, had a robot k taken " +
      iid + " instead of " + (alt.a || "no robot") + ": w(" + iid + ", k) - w(" + iid + ", " + (alt.a || "-") +
      ") - the w of the instances k holds on the abilities " + iid + " needs (" + slotsOf(inst.ability).join(" and ") +
      "), which it gives up. Exchange: " + (alt.a || "the robot that took it") + " takes in turn what k gave up, + their w " +
      "(n/r: a pair the trace does not record, one no optimal assignment needs; -: nothing to exchange). " +
      "Everyone else keeps theirs; the N_min rows are not checked and nothing is re-solved. " +
      "A positive change (red) would have raised PI.");
  }

  // --- highlight ---------------------------------------------------------------------------
  function hover(robot, inst) {
    state.hlRobot = robot;
    state.hlInst = inst;
    applyHighlight();
  }
  function applyHighlight() {
    const rec = R[state.k];
    if (!rec) return;
    const robots = new Set(), insts = new Set();
    if (state.hlRobot) {
      robots.add(state.hlRobot);
      const rob = (rec.robots || []).find((r) => r.id === state.hlRobot);
      if (rob && !state.hlInst) { if (rob.sense) insts.add(rob.sense); if (rob.act) insts.add(rob.act); }
    }
    if (state.hlInst) {
      insts.add(state.hlInst);
      const inst = (rec.instances || []).find((i) => i.id === state.hlInst);
      if (inst && inst.assigned && !state.hlRobot) robots.add(inst.assigned);
    }
    document.querySelectorAll(".hl").forEach((e) => e.classList.remove("hl"));
    const hr = state.hlRobot, hi = state.hlInst;
    document.querySelectorAll("[data-robot], [data-inst]").forEach((e) => {
      const r = e.getAttribute("data-robot"), i = e.getAttribute("data-inst");
      let on;
      if (e.classList.contains("w")) {  // a matrix cell: the hovered row, column or pair
        on = hr && hi ? r === hr && i === hi : hr ? r === hr : i === hi;
      } else if (e.classList.contains("assign")) {  // a robot-to-instance line
        on = robots.has(r) && insts.has(i);
      } else if (i !== null) {  // an instance: its rows and its target
        on = insts.has(i);
      } else {  // a robot: its body, sector, row and column
        on = robots.has(r);
      }
      if (on) e.classList.add("hl");
    });
    $("matrix").setAttribute("data-hl", (state.hlInst || "") + "|" + (state.hlRobot || ""));
  }

  // --- showing a moment ----------------------------------------------------------------------
  function show(k, tau, fromSlider) {
    k = Math.max(0, Math.min(R.length - 1, k));
    const newCycle = k !== state.k;
    state.k = k;
    state.tau = tau;
    state.frame = frameAt(k, tau);
    if (newCycle) { drawCycle(k); drawPanels(k); }
    drawMoving(k, tau);
    const rec = R[k];
    $("cycle").textContent = String(rec.cycle);
    $("time").textContent = (rec.t + tau).toFixed(tau > 0 ? 1 : 0);
    $("within").textContent = tau > 0 ? "(" + tau.toFixed(1) + " s into cycle " + rec.cycle + ")" :
      (k === R.length - 1 && !M.end ? "(the trace ends here: no end line)" : "");
    if (!fromSlider) $("slider").value = String(state.frame);
    document.body.setAttribute("data-cycle", String(rec.cycle));
  }
  function showFrame(f) {
    f = Math.max(0, Math.min(frames.length - 1, f));
    show(frames[f].k, frames[f].tau, true);
    $("slider").value = String(f);
  }

  // --- zoom and pan ------------------------------------------------------------------------
  function setView(v) {
    state.view = v;
    svg.setAttribute("viewBox", v.map((x) => x.toFixed(3)).join(" "));
  }
  function fit(b) {  // b: [x0, y0, x1, y1] in world coordinates; null: the whole world
    const m = 0.15;
    b = b || [-m, -m, W + m, H + m];
    // Widen the region to the panel's proportions (the world's), about its centre.
    let w = b[2] - b[0], hh = b[3] - b[1];
    const want = (W + 2 * m) / (H + 2 * m);
    if (w / hh < want) w = hh * want; else hh = w / want;
    const cx = (b[0] + b[2]) / 2, cy = (b[1] + b[3]) / 2;
    setView([cx - w / 2, H - (cy + hh / 2), w, hh]);
  }
  function setupZoom() {
    $("fit-world").addEventListener("click", () => fit(null));
    $("fit-activity").addEventListener("click", () => fit(M.activity));
    svg.addEventListener("wheel", (ev) => {
      ev.preventDefault();
      const v = state.view, r = svg.getBoundingClientRect();
      const s = Math.min(v[2] / r.width, v[3] / r.height);
      const ox = v[0] + (ev.clientX - r.left - (r.width - v[2] / s) / 2) * s;
      const oy = v[1] + (ev.clientY - r.top - (r.height - v[3] / s) / 2) * s;
      const z = ev.deltaY > 0 ? 1.15 : 1 / 1.15;
      setView([ox - (ox - v[0]) * z, oy - (oy - v[1]) * z, v[2] * z, v[3] * z]);
    }, { passive: false });
    let drag = null;
    svg.addEventListener("mousedown", (ev) => { drag = [ev.clientX, ev.clientY, state.view.slice()]; svg.classList.add("dragging"); });
    window.addEventListener("mouseup", () => { drag = null; svg.classList.remove("dragging"); });
    window.addEventListener("mousemove", (ev) => {
      if (!drag) return;
      const r = svg.getBoundingClientRect(), v = drag[2];
      const s = Math.max(v[2] / r.width, v[3] / r.height);
      setView([v[0] - (ev.clientX - drag[0]) * s, v[1] - (ev.clientY - drag[1]) * s, v[2], v[3]]);
    });
  }

  // --- playing ---------------------------------------------------------------------------
  let last = null;
  function tick(now) {
    if (!state.playing) { last = null; return; }
    if (last !== null) {
      const speed = Number($("speed").value) || 10;
      let t = R[state.k].t + state.tau + (now - last) / 1000 * speed;
      let k = state.k;
      while (k + 1 < R.length && R[k + 1].t <= t + 1e-9) k++;
      const lastFrame = frames[frames.length - 1];
      const end = R[lastFrame.k].t + lastFrame.tau;
      if (t >= end) { t = end; k = lastFrame.k; state.playing = false; $("play").textContent = "play"; }
      show(k, Math.max(0, t - R[k].t));
    }
    last = now;
    if (state.playing) requestAnimationFrame(tick);
  }
  function play(on) {
    state.playing = on === undefined ? !state.playing : on;
    if (state.playing && state.frame >= frames.length - 1) show(0, 0);
    $("play").textContent = state.playing ? "pause" : "play";
    if (state.playing) { last = null; requestAnimationFrame(tick); }
  }
  const step = (d) => { play(false); show(state.k + d, 0); };

  // --- the legend ------------------------------------------------------------------------
  function legend() {
    const box = $("legend");
    const item = (sw, text) => { const d = h("div", {}, box); d.appendChild(sw); d.appendChild(document.createTextNode(text)); };
    const sw = (style) => h("span", { class: "sw", style });
    const icon = (draw) => { const s = document.createElementNS(NS, "svg"); s.setAttribute("width", 22); s.setAttribute("height", 14); draw(s); return s; };
    for (const t of M.tasks) item(sw("background:" + colourOf(t)), "task: " + (M.task_labels[t] || t));
    item(icon((s) => el("circle", { cx: 11, cy: 7, r: 6, fill: "#bbb", stroke: "#000" }, s)),
      "robot body: colour of its acting task (white: none); thick rim: grasping; dashed: handling, apart; red dotted rim: not heard");
    if (M.detail === "light") {  // a light trace has the sectors, not what they saw
      item(icon((s) => el("path", { d: "M2 12 L20 2 L20 12 Z", fill: "none", stroke: "#555" }, s)),
        "sector: its last shot, colour of the sensing task that aimed it (light trace: what it saw and the gray cells not recorded)");
    } else {
      item(icon((s) => el("path", { d: "M2 12 L20 2 L20 12 Z", fill: "#bbb", "fill-opacity": 0.6, stroke: "#555" }, s)),
        "sector: its last shot, colour of the sensing task that aimed it; filled: what it saw");
      item(icon((s) => el("path", { d: "M2 12 L20 2 L20 12 Z", fill: "none", stroke: "#555" }, s)),
        "outline-only sector: the shot saw nothing (hidden or lost)");
    }
    item(icon((s) => { el("path", { d: "M5 7 L11 1 L17 7 L11 13 Z", fill: "#0072B2", stroke: "#0072B2" }, s); }),
      "instance target (filled: required, hollow: optional); dotted line: to the robot it went to");
    if (M.detail !== "light") item(sw("background:" + M.colour.gray + ";opacity:.6"), "cell that needs searching");
    item(sw("background:" + M.colour.removable), "known obstacle, removable (hatched)");
    item(sw("background:" + M.colour.fixed), "known obstacle, unremovable");
    item(sw("background:" + M.colour.truth + ";border:1px dashed #8c8c8c"), "obstacle (ground truth)");
    item(sw("background:" + M.colour.object + ";border:1px solid #000"), "the truck, where the planner believes it");
    item(sw("border:1px dashed #6b6b6b"), "true truck / robot, where over " + Math.round(M.truth_apart * 100) + " cm off");
    item(icon((s) => el("line", { x1: 1, y1: 7, x2: 21, y2: 7, stroke: "#000", "stroke-dasharray": "4 2" }, s)),
      "planned subgoals (x) to the goal (circle: tolerance); solid: the path so far");
  }

  // --- start -----------------------------------------------------------------------------
  function start() {
    const end = M.end ? M.end.status + " at " + M.end.time_s + " s" + (M.end.reason ? " (" + M.end.reason + ")" : "")
      : "no end line (interrupted or crashed)";
    $("title").textContent = M.name + " (seed " + M.seed + ")";
    $("subtitle").textContent = (M.description ? M.description + " - " : "") + R.length + " cycles of " + M.cycle_s +
      " s; assigner " + M.assigner + "; " + end + "; trace format " + M.format + (M.detail === "light" ? " (light)" : "") + ", written by cotransport " + M.version;
    for (const w of M.warnings || []) h("li", {}, $("warnings"), w);
    setupWorld();
    const defs = el("defs", {}, svg);
    const pat = el("pattern", { id: "hatch", patternUnits: "userSpaceOnUse", width: 0.12, height: 0.12,
      patternTransform: "rotate(45)" }, defs);
    el("line", { x1: 0, y1: 0, x2: 0, y2: 0.12, stroke: "#000", "stroke-width": 0.025, "stroke-opacity": 0.6 }, pat);
    // The region where things happened when it is much smaller than the world.
    const a = M.activity;
    const small = a && (a[2] - a[0]) * (a[3] - a[1]) < 0.6 * W * H;
    fit(small ? a : null);
    setupZoom();
    legend();
    const slider = $("slider");
    slider.max = String(frames.length - 1);
    slider.addEventListener("input", () => { play(false); showFrame(Number(slider.value)); });
    $("play").addEventListener("click", () => play());
    $("prev").addEventListener("click", () => step(-1));
    $("next").addEventListener("click", () => step(1));
    document.addEventListener("keydown", (ev) => {
      if (ev.target && ev.target.tagName === "SELECT") return;
      if (ev.key === "ArrowRight" || ev.key === "ArrowLeft") {
        ev.preventDefault();
        const d = ev.key === "ArrowRight" ? 1 : -1;
        if (ev.shiftKey) { play(false); showFrame(state.frame + d); } else step(d);
      } else if (ev.key === " ") { ev.preventDefault(); play(); }
      else if (ev.key === "Home") { ev.preventDefault(); step(-R.length); }
      else if (ev.key === "End") { ev.preventDefault(); step(R.length); }
    });
    show(0, 0);
  }

  // For tests and the console: the data, the timeline and a way to move.
  window.cotransportView = {
    meta: M, records: R, derived: DER, frames, state,
    showCycle: (k) => { play(false); show(k, 0); },
    showFrame: (f) => { play(false); showFrame(f); },
    pick: (iid, rid) => pick(iid, rid),
  };
  start();
})();
