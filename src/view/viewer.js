// The gpc viewer: plays the episodes embedded in the page (map, trajectory, laser fan, wheel
// commands, laser minimum, goal distance, the branch each conditional took), and shows a run's
// fitness curve and history or a bench's thumbnails. Hand-written, no libraries, no network.
// URL hash: #ep=K (episode), #step=N or #step=last, #selftest (writes a JSON report into
// <pre id=result> for the browser test).
(function () {
  "use strict";
  var NS = "http://www.w3.org/2000/svg";
  var BEAMS = 680;
  var HALF_FOV = (120 * Math.PI) / 180;
  var BEAM_STEP = (240 * Math.PI) / 180 / (BEAMS - 1);
  var MAP_W = 620;
  var MAP_H = 560;
  var D = JSON.parse(document.getElementById("gpc-data").textContent);

  function $(id) {
    return document.getElementById(id);
  }

  function el(tag, attrs, parent, text) {
    var isSvg = ["svg", "g", "path", "circle", "polyline", "polygon", "line", "rect", "text", "use", "defs"].indexOf(tag) >= 0;
    var e = isSvg ? document.createElementNS(NS, tag) : document.createElement(tag);
    for (var k in attrs || {}) {
      if (attrs[k] !== null && attrs[k] !== undefined) e.setAttribute(k, attrs[k]);
    }
    if (text !== undefined) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }

  function fmt(x, d) {
    return x === null || x === undefined || !isFinite(x) ? "-" : Number(x).toFixed(d);
  }

  function hashArgs() {
    var out = {};
    location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
      if (!kv) return;
      var i = kv.indexOf("=");
      out[i < 0 ? kv : kv.slice(0, i)] = i < 0 ? true : decodeURIComponent(kv.slice(i + 1));
    });
    return out;
  }

  // ---- maps ---------------------------------------------------------------------------
  // Map coordinates are metres with y up; SVG user units are metres with y down: (x, -y).

  function pts(flat) {
    var s = [];
    for (var i = 0; i + 1 < flat.length; i += 2) s.push(flat[i] + "," + -flat[i + 1]);
    return s.join(" ");
  }

  function viewBox(m) {
    var b = m.bounds;
    return b[0] + " " + -b[3] + " " + (b[2] - b[0]) + " " + (b[3] - b[1]);
  }

  // Thumbnails draw their map with <use>, whose copies page styles do not reach: they get
  // presentation attributes instead of classes.
  var THUMB_LOOK = {
    obst: { fill: "#a8d8f0", stroke: "#2b6f97", "stroke-width": 0.5, "vector-effect": "non-scaling-stroke" },
    wall: { fill: "none", stroke: "#2b6f97", "stroke-width": 2, "vector-effect": "non-scaling-stroke" },
    goal: { fill: "#ffd400", stroke: "#967800", "stroke-width": 1, "vector-effect": "non-scaling-stroke" },
  };

  function drawMap(g, m, detail) {
    var b = m.bounds;
    var look = function (cls, attrs) {
      if (detail) attrs["class"] = cls;
      else for (var k in THUMB_LOOK[cls]) attrs[k] = THUMB_LOOK[cls][k];
      return attrs;
    };
    el("rect", { x: b[0], y: -b[3], width: b[2] - b[0], height: b[3] - b[1], fill: "#fff" }, g);
    m.boxes.forEach(function (o) {
      var c = Math.cos(o[4]), s = Math.sin(o[4]), hx = o[2] / 2, hy = o[3] / 2, p = [];
      [[-1, -1], [1, -1], [1, 1], [-1, 1]].forEach(function (k) {
        p.push(o[0] + c * k[0] * hx - s * k[1] * hy, o[1] + s * k[0] * hx + c * k[1] * hy);
      });
      el("polygon", look("obst", { points: pts(p) }), g);
    });
    m.circles.forEach(function (o) {
      el("circle", look("obst", { cx: o[0], cy: -o[1], r: o[2] }), g);
    });
    m.polygons.forEach(function (p) {
      el("polygon", look("obst", { points: pts(p) }), g);
    });
    m.lines.forEach(function (p) {
      el("polyline", look("wall", { points: pts(p) }), g);
    });
    if (m.walls && detail) {
      el("rect", { x: b[0], y: -b[3], width: b[2] - b[0], height: b[3] - b[1], class: "border" }, g);
    }
    el("circle", look("goal", { cx: m.goal[0], cy: -m.goal[1], r: m.goal_radius }), g);
    if (detail) {
      var st = m.start, r = m.body_radius;
      el("circle", { cx: st[0], cy: -st[1], r: r, class: "start" }, g);
      el("line", { x1: st[0], y1: -st[1], x2: st[0] + r * Math.cos(st[2]), y2: -(st[1] + r * Math.sin(st[2])), class: "start" }, g);
    }
  }

  // ---- episodes -----------------------------------------------------------------------

  function decodeScan(b64, rows) {
    if (!b64) return null;
    var bin = atob(b64);
    if (bin.length !== rows * BEAMS * 2) return null;
    var out = new Uint16Array(rows * BEAMS);
    for (var i = 0; i < out.length; i++) out[i] = bin.charCodeAt(2 * i) | (bin.charCodeAt(2 * i + 1) << 8);
    return out;
  }

  function beamMask(ranges) {
    var m = new Uint8Array(BEAMS);
    (ranges || []).forEach(function (r) {
      for (var i = r[0]; i < r[1] && i < BEAMS; i++) m[i] = 1;
    });
    return m;
  }

  var cur = null; // the episode shown
  var playing = false, speed = 1, acc = 0, lastTs = null;

  function outcomeText(o) {
    var s = o.reached ? "goal reached at " + fmt(o.time_to_goal, 1) + " s" : "not reached: " + fmt(o.final_distance, 2) + " m from the goal";
    return s + ", " + o.collisions + " collision" + (o.collisions === 1 ? "" : "s");
  }

  function showEpisode(k, step) {
    pause();
    var ep = D.episodes[k];
    var m = D.maps[ep.map];
    var ctl = ep.controller === null || ep.controller === undefined ? null : D.controllers[ep.controller];
    var n = ep.x.length;
    cur = {
      k: k, ep: ep, m: m, ctl: ctl, n: n,
      stride: ep.scan_stride || 1,
      scan: decodeScan(ep.scan, Math.ceil(n / (ep.scan_stride || 1))),
      read: beamMask(ctl ? ctl.beams : [[0, BEAMS]]),
      pts: ep.x.map(function (x, i) { return x + "," + -ep.y[i]; }),
      plots: [], step: 0,
    };
    $("player").hidden = false;
    Array.prototype.forEach.call($("tabs").children, function (b) {
      b.classList.toggle("on", +b.dataset.ep === k);
    });
    drawEpisodeMap();
    drawPlots();
    drawExpr();
    var slider = $("slider");
    slider.max = Math.max(0, n - 1);
    var legend = $("legend");
    legend.textContent = "";
    legend.appendChild(document.createTextNode(ep.title + ": " + outcomeText(ep.outcome) + ". "));
    var sw = function (color, text) {
      el("span", { class: "sw", style: "background:" + color }, legend);
      legend.appendChild(document.createTextNode(text));
    };
    sw("#d6402a", "path");
    sw("#f08c00", "beams the controller reads");
    sw("#9a9a9a", "other beams");
    sw("#ff00ff", "robot");
    sw("#d00000", "collision");
    if (!cur.scan) legend.appendChild(document.createTextNode(" (no laser data embedded for this episode)"));
    else if (cur.stride > 1) legend.appendChild(document.createTextNode(" (the laser of every " + cur.stride + "th step is embedded)"));
    if (ep.note) legend.appendChild(document.createTextNode(" " + ep.note));
    setStep(step === "last" ? n - 1 : +step || 0);
  }

  function drawEpisodeMap() {
    var m = cur.m, ep = cur.ep, svgEl = $("map");
    svgEl.textContent = "";
    var b = m.bounds, w = b[2] - b[0], h = b[3] - b[1];
    var scale = Math.min(MAP_W / w, MAP_H / h);
    svgEl.setAttribute("viewBox", viewBox(m));
    svgEl.setAttribute("width", Math.round(w * scale));
    svgEl.setAttribute("height", Math.round(h * scale));
    drawMap(el("g", {}, svgEl), m, true);
    el("polyline", { points: cur.pts.join(" "), class: "path-all" }, svgEl);
    cur.trail = el("polyline", { class: "trail" }, svgEl);
    cur.fan = el("path", { class: "fan" }, svgEl);
    cur.beams = el("path", { id: "beams", class: "beams" }, svgEl);
    cur.beamsRead = el("path", { id: "beams-read", class: "beams-read" }, svgEl);
    var cross = 6 / scale;
    ep.outcome.collision_points.forEach(function (p) {
      var x = p[0], y = -p[1];
      el("path", { d: "M" + (x - cross) + "," + (y - cross) + "L" + (x + cross) + "," + (y + cross) + "M" + (x - cross) + "," + (y + cross) + "L" + (x + cross) + "," + (y - cross), class: "hit" }, svgEl);
    });
    var r = m.body_radius;
    cur.robot = el("g", { id: "robot" }, svgEl);
    el("circle", { id: "robot-body", cx: 0, cy: 0, r: r }, cur.robot);
    el("line", { id: "robot-heading", x1: 0, y1: 0, x2: r, y2: 0 }, cur.robot);
  }

  function drawFan(s) {
    if (!cur.scan) {
      cur.fan.setAttribute("d", "");
      cur.beams.setAttribute("d", "");
      cur.beamsRead.setAttribute("d", "");
      return;
    }
    // With a stride, the scan of the latest step that has one, drawn from that step's pose.
    var row = Math.floor(s / cur.stride);
    s = row * cur.stride;
    var ep = cur.ep, th = ep.theta[s], off = cur.m.laser_offset;
    var c = Math.cos(th), sn = Math.sin(th);
    var sx = ep.x[s] + c * off[0] - sn * off[1], sy = ep.y[s] + sn * off[0] + c * off[1];
    var o = "M" + sx.toFixed(4) + "," + (-sy).toFixed(4);
    var fan = [o], other = [], read = [];
    for (var i = 0; i < BEAMS; i++) {
      var a = th + HALF_FOV - i * BEAM_STEP, r = cur.scan[row * BEAMS + i] / 1000;
      var e = (sx + r * Math.cos(a)).toFixed(4) + "," + (-(sy + r * Math.sin(a))).toFixed(4);
      fan.push("L" + e);
      (cur.read[i] ? read : other).push(o + "L" + e);
    }
    cur.fan.setAttribute("d", fan.join("") + "Z");
    cur.beams.setAttribute("d", other.join(""));
    cur.beamsRead.setAttribute("d", read.join(""));
  }

  function setStep(s) {
    if (!cur) return;
    s = Math.max(0, Math.min(cur.n - 1, Math.round(s)));
    cur.step = s;
    var ep = cur.ep;
    var deg = (ep.theta[s] * 180) / Math.PI;
    cur.robot.setAttribute("transform", "translate(" + ep.x[s] + "," + -ep.y[s] + ") rotate(" + -deg + ")");
    cur.robot.classList.toggle("contact", ep.contact[s] === "1");
    cur.trail.setAttribute("points", cur.pts.slice(0, s + 1).join(" "));
    drawFan(s);
    $("slider").value = s;
    var t = s * ep.dt;
    $("clock").textContent = "t " + fmt(t, 1) + " s  step " + s + "/" + (cur.n - 1);
    var last = s === cur.n - 1;
    $("status").textContent =
      "pose      x " + fmt(ep.x[s], 3) + " m   y " + fmt(ep.y[s], 3) + " m   heading " + fmt(deg, 1) + " deg\n" +
      "wheels    left " + fmt(ep.wheel_l[s], 3) + "   right " + fmt(ep.wheel_r[s], 3) + " rad/s" + (last ? " (the last step's)" : "") + "\n" +
      (ep.cmd_l ? "commanded left " + fmt(ep.cmd_l[s], 3) + "   right " + fmt(ep.cmd_r[s], 3) + " rad/s (the wheels above: what latency and noise made of it)\n" : "") +
      "laser min " + fmt(ep.laser_min[s], 3) + " m   goal distance " + fmt(ep.goal_dist[s], 3) + " m\n" +
      (last ? "final state: " + outcomeText(ep.outcome) : ep.contact[s] === "1" ? "CONTACT: this step's motion ends against an obstacle" : " ");
    cur.plots.forEach(function (p) { p.cursor(s); });
    markExpr(s);
  }

  // ---- plots --------------------------------------------------------------------------

  function plot(parent, title, series, n, dt, onPick) {
    var W = 470, H = 92, L = 40, R = 8, T = 14, B = 14;
    var svgEl = el("svg", { class: "plot", width: W, height: H, viewBox: "0 0 " + W + " " + H }, parent);
    var lo = Infinity, hi = -Infinity;
    series.forEach(function (sr) {
      sr.values.forEach(function (v) {
        if (v !== null && isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
      });
    });
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
    var pad = (hi - lo) * 0.06;
    lo -= pad; hi += pad;
    var X = function (i) { return L + ((W - L - R) * i) / Math.max(1, n - 1); };
    var Y = function (v) { return T + ((H - T - B) * (hi - v)) / (hi - lo); };
    el("line", { x1: L, y1: T, x2: L, y2: H - B, class: "axis" }, svgEl);
    el("line", { x1: L, y1: H - B, x2: W - R, y2: H - B, class: "axis" }, svgEl);
    if (lo < 0 && hi > 0) el("line", { x1: L, y1: Y(0), x2: W - R, y2: Y(0), class: "axis" }, svgEl);
    el("text", { x: 2, y: T + 4 }, svgEl, fmt(hi - pad, 2));
    el("text", { x: 2, y: H - B }, svgEl, fmt(lo + pad, 2));
    el("text", { x: W - R, y: H - 2, "text-anchor": "end" }, svgEl, fmt((n - 1) * dt, 1) + " s");
    var tx = L + 4;
    el("text", { x: tx, y: 10, style: "fill:#1e1e1e" }, svgEl, title);
    tx += 7 * title.length + 10;
    series.forEach(function (sr) {
      var p = [];
      sr.values.forEach(function (v, i) {
        if (v !== null && isFinite(v)) p.push(X(i).toFixed(1) + "," + Y(v).toFixed(1));
      });
      el("polyline", { points: p.join(" "), fill: "none", stroke: sr.color, "stroke-width": 1.3 }, svgEl);
      if (sr.label) {
        el("line", { x1: tx, y1: 7, x2: tx + 12, y2: 7, stroke: sr.color, "stroke-width": 2 }, svgEl);
        el("text", { x: tx + 15, y: 10 }, svgEl, sr.label);
        tx += 22 + 6 * sr.label.length;
      }
    });
    var contact = cur.ep.contact;
    var d = "";
    for (var i = 0; i < contact.length; i++) {
      if (contact[i] === "1") d += "M" + X(i).toFixed(1) + "," + (H - B) + "v-5";
    }
    if (d) el("path", { d: d, class: "contact" }, svgEl);
    var cursor = el("line", { y1: T, y2: H - B, class: "cursor" }, svgEl);
    svgEl.addEventListener("click", function (e) {
      var r = svgEl.getBoundingClientRect();
      var x = ((e.clientX - r.left) * W) / r.width;
      onPick(((x - L) / (W - L - R)) * (n - 1));
    });
    return {
      cursor: function (s) {
        cursor.setAttribute("x1", X(s));
        cursor.setAttribute("x2", X(s));
      },
    };
  }

  function drawPlots() {
    var box = $("plots"), ep = cur.ep, n = cur.n;
    box.textContent = "";
    cur.plots = [];
    if (!ep.wheel_l) return;
    var pick = function (s) { pause(); setStep(s); };
    var wheels = [
      { values: ep.wheel_l, color: "#2b6fd6", label: "left" },
      { values: ep.wheel_r, color: "#d6402a", label: "right" },
    ];
    if (ep.cmd_l) {
      wheels.push({ values: ep.cmd_l, color: "#9dbcf0", label: "cmd l" });
      wheels.push({ values: ep.cmd_r, color: "#f0a99d", label: "cmd r" });
    }
    cur.plots.push(plot(box, ep.cmd_l ? "wheels, executed and commanded (rad/s)" : "wheel commands (rad/s)", wheels, n, ep.dt, pick));
    cur.plots.push(plot(box, "laser minimum (m)", [{ values: ep.laser_min, color: "#f08c00" }], n, ep.dt, pick));
    cur.plots.push(plot(box, "goal distance (m)", [{ values: ep.goal_dist, color: "#1a8f3c" }], n, ep.dt, pick));
  }

  // ---- the expression -----------------------------------------------------------------

  var WIDTH = 64;

  function flatLen(nd) {
    if (nd.len !== undefined) return nd.len;
    var l = nd.t.length;
    if (nd.a) {
      l += 2;
      nd.a.forEach(function (c, i) { l += flatLen(c) + (i ? 2 : 0); });
    }
    nd.len = l;
    return l;
  }

  function renderNode(nd, indent, parent, list) {
    var span = el("span", { class: "node k-" + nd.k + (nd.f ? " frozen" : "") }, parent);
    nd.el = span;
    el("span", { class: "op" }, span, nd.t);
    if (nd.c !== undefined) {
      nd.badge = el("span", { class: "badge" }, span);
      list.push(nd);
    }
    if (!nd.a) return;
    var broken = indent + flatLen(nd) > WIDTH;
    span.appendChild(document.createTextNode("("));
    nd.a.forEach(function (c, i) {
      if (broken) span.appendChild(document.createTextNode("\n" + " ".repeat(indent + 2)));
      renderNode(c, indent + 2, span, list);
      if (i + 1 < nd.a.length) span.appendChild(document.createTextNode(broken ? "," : ", "));
    });
    if (broken) span.appendChild(document.createTextNode("\n" + " ".repeat(indent)));
    span.appendChild(document.createTextNode(")"));
  }

  function drawExpr() {
    var pre = $("expr"), ctl = cur.ctl;
    pre.textContent = "";
    $("conds").textContent = "";
    $("ctl-name").textContent = ctl ? ctl.name : "";
    cur.condNodes = [];
    cur.root = null;
    if (!ctl || !ctl.expr) {
      pre.textContent = ctl ? "(not an expression: no branches to show)" : "";
      return;
    }
    // A fresh copy: layout fields are cached on the nodes.
    cur.root = JSON.parse(JSON.stringify(ctl.expr));
    renderNode(cur.root, 0, pre, cur.condNodes);
    if (!cur.ep.branches && ctl.conditionals > 0) {
      $("conds").textContent = "(branches not recorded for this episode)";
    }
  }

  // What conditional k did at step s: {then, start, hold}.
  function branchAt(k, s) {
    var b = cur.ep.branches && cur.ep.branches[k];
    if (!b || !b.then.length) return null;
    s = Math.min(s, b.then.length - 1);
    return {
      kind: b.kind,
      then: b.then[s] === "1",
      start: b.start ? b.start[s] === "1" : false,
      hold: b.hold ? b.hold[s] : 0,
    };
  }

  function markNode(nd, on, s) {
    nd.el.classList.toggle("off", !on);
    if (!nd.a) return;
    var use = nd.a.map(function () { return on; });
    var br = nd.c !== undefined ? branchAt(nd.c, s) : null;
    if (br) {
      var dt = cur.ep.dt;
      if (br.kind === "ifGreater") {
        use = [on, on, on && br.then, on && !br.then];
        nd.badge.textContent = br.then ? "c" : "d";
        nd.badge.className = "badge" + (br.then ? "" : " e");
        nd.a[br.then ? 2 : 3].el.classList.add("taken");
      } else {
        var tested = br.then || br.start;
        use = [on && tested, on && tested, on && br.then, on && br.start, on && !br.then];
        var left = br.hold < 0 ? "never ends" : fmt((br.hold + 1) * dt, 1) + " s";
        nd.badge.textContent = br.then ? "c" : (br.start ? "e start " : "e ") + left;
        nd.badge.className = "badge" + (br.then ? "" : " e");
        nd.a[br.then ? 2 : 4].el.classList.add("taken");
      }
    }
    nd.a.forEach(function (c, i) { markNode(c, use[i], s); });
  }

  function markExpr(s) {
    if (!cur.root) return;
    Array.prototype.forEach.call($("expr").querySelectorAll(".taken"), function (e) { e.classList.remove("taken"); });
    markNode(cur.root, true, s);
    var lines = [];
    var seen = {};
    cur.condNodes.forEach(function (nd) {
      if (seen[nd.c]) return;
      seen[nd.c] = true;
      var br = branchAt(nd.c, s);
      if (!br) return;
      var dt = cur.ep.dt, what;
      if (br.kind === "ifGreater") {
        what = br.then ? "c (a1 > b1)" : "d (a1 <= b1, or NaN)";
      } else if (br.then) {
        what = "c: timer at 0 and a1 > b1 (normal driving)";
      } else {
        var left = br.hold < 0 ? "never ends" : br.hold + " more step" + (br.hold === 1 ? "" : "s") + " (" + fmt((br.hold + 1) * dt, 1) + " s including this one)";
        what = (br.start ? "e: manoeuvre starts (a1 <= b1), " : "e: manoeuvre continues, ") + left;
      }
      lines.push("#" + (lines.length + 1) + " " + nd.t + ": " + what);
    });
    $("conds").textContent = lines.join("\n") + (cur.n - 1 === s && lines.length ? "\n(final state: the last step's branches)" : "");
  }

  // ---- playback -----------------------------------------------------------------------

  function pause() {
    playing = false;
    $("play").textContent = "play";
  }

  function play() {
    if (!cur) return;
    if (cur.step >= cur.n - 1) setStep(0);
    playing = true;
    acc = 0;
    lastTs = null;
    $("play").textContent = "pause";
    requestAnimationFrame(tick);
  }

  function tick(ts) {
    if (!playing) return;
    if (lastTs !== null) {
      acc += (((ts - lastTs) / 1000) * speed) / (cur.ep.dt || 0.1);
      var k = Math.floor(acc);
      if (k > 0) {
        acc -= k;
        setStep(cur.step + k);
        if (cur.step >= cur.n - 1) { pause(); return; }
      }
    }
    lastTs = ts;
    requestAnimationFrame(tick);
  }

  $("play").addEventListener("click", function () { playing ? pause() : play(); });
  $("speed").addEventListener("change", function (e) { speed = +e.target.value; });
  $("slider").addEventListener("input", function (e) { pause(); setStep(+e.target.value); });
  document.addEventListener("keydown", function (e) {
    if (!cur || e.target.tagName === "SELECT") return;
    if (e.key === " ") { e.preventDefault(); playing ? pause() : play(); }
    else if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
      if (e.target === $("slider")) return;
      e.preventDefault();
      pause();
      setStep(cur.step + (e.key === "ArrowRight" ? 1 : -1) * (e.shiftKey ? 10 : 1));
    }
  });

  function drawTabs(indices) {
    var tabs = $("tabs");
    tabs.textContent = "";
    indices.forEach(function (k) {
      var ep = D.episodes[k], o = ep.outcome;
      var ok = o.reached && o.collisions === 0;
      var b = el("button", { type: "button", class: ok ? "good" : "bad", title: outcomeText(o) }, tabs, ep.title);
      b.dataset.ep = k;
      b.addEventListener("click", function () { showEpisode(k, 0); });
    });
  }

  // ---- a run --------------------------------------------------------------------------

  function drawRun(run) {
    var box = $("run-panel");
    box.hidden = false;
    el("h2", {}, box, "run " + run.name + ": fitness " + run.fitness + " (" + (run.maximise ? "higher" : "lower") + " is better)");
    var grid = el("div", { class: "run-grid" }, box);
    var st = run.stats, n = st.generation.length;
    var W = 520, H = 230, L = 46, R = 10, T = 22, B = 24;
    var s = el("svg", { class: "plot", width: W, height: H, viewBox: "0 0 " + W + " " + H, id: "fitness" }, grid);
    var lo = Infinity, hi = -Infinity;
    ["best", "mean", "best_so_far"].forEach(function (k) {
      st[k].forEach(function (v) { if (v !== null && isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } });
    });
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-12) { lo -= 1; hi += 1; }
    var g0 = st.generation[0] || 0, g1 = st.generation[n - 1] || 1;
    var X = function (g) { return L + ((W - L - R) * (g - g0)) / Math.max(1, g1 - g0); };
    var Y = function (v) { return T + ((H - T - B) * (hi - v)) / (hi - lo); };
    el("line", { x1: L, y1: T, x2: L, y2: H - B, class: "axis" }, s);
    el("line", { x1: L, y1: H - B, x2: W - R, y2: H - B, class: "axis" }, s);
    el("text", { x: 2, y: T + 4 }, s, fmt(hi, 3));
    el("text", { x: 2, y: H - B }, s, fmt(lo, 3));
    el("text", { x: L, y: H - 6 }, s, "generation " + g0);
    el("text", { x: W - R, y: H - 6, "text-anchor": "end" }, s, String(g1));
    var tx = L + 4;
    [["best", "#2b6fd6", "best of generation"], ["mean", "#9a9a9a", "mean"], ["best_so_far", "#d6402a", "best so far"]].forEach(function (c) {
      var p = [];
      st[c[0]].forEach(function (v, i) { if (v !== null && isFinite(v)) p.push(X(st.generation[i]).toFixed(1) + "," + Y(v).toFixed(1)); });
      el("polyline", { points: p.join(" "), fill: "none", stroke: c[1], "stroke-width": 1.5 }, s);
      el("line", { x1: tx, y1: 10, x2: tx + 12, y2: 10, stroke: c[1], "stroke-width": 2 }, s);
      el("text", { x: tx + 15, y: 13 }, s, c[2]);
      tx += 26 + 6 * c[2].length;
    });
    var cursor = el("line", { y1: T, y2: H - B, class: "cursor", visibility: "hidden" }, s);
    var side = el("div", {}, grid);
    if (run.quality.length) drawQuality(box, run.quality);
    el("h3", {}, side, run.history.length ? "best controller of each generation (click a row)" : "no per-generation history in this run (history.jsonl)");
    if (!run.history.length) return;
    var wrap = el("div", { id: "history" }, side);
    var table = el("table", {}, wrap);
    var head = el("tr", {}, table);
    ["gen", "fitness", "size", "expression"].forEach(function (h) { el("th", {}, head, h); });
    var treeBox = el("pre", { id: "gen-tree" }, side, "");
    var prev = null;
    run.history.forEach(function (h) {
      var improved = prev === null || (run.maximise ? h.fitness > prev : h.fitness < prev);
      if (improved && h.fitness !== null) prev = h.fitness;
      var tr = el("tr", { class: improved ? "improved" : "" }, table);
      el("td", {}, tr, String(h.generation));
      el("td", {}, tr, typeof h.fitness === "number" ? fmt(h.fitness, 4) : String(h.fitness));
      el("td", {}, tr, String(h.size));
      el("td", { class: "tree", title: h.tree }, tr, h.tree);
      tr.addEventListener("click", function () {
        Array.prototype.forEach.call(table.querySelectorAll(".sel"), function (r) { r.classList.remove("sel"); });
        tr.classList.add("sel");
        treeBox.textContent = "generation " + h.generation + ", fitness " + h.fitness + ", " + h.size + " nodes:\n" + h.tree;
        cursor.setAttribute("x1", X(h.generation));
        cursor.setAttribute("x2", X(h.generation));
        cursor.setAttribute("visibility", "visible");
      });
    });
  }

  // The search-quality curve: each validation suite's success, and all of them pooled, of
  // the sampled generations' best against the training episodes spent to find it.
  function drawQuality(box, rows) {
    el("h3", {}, box, "search quality: validation success of the generation's best against training episodes");
    var W = 520, H = 230, L = 46, R = 10, T = 22, B = 24;
    var s = el("svg", { class: "plot", width: W, height: H, viewBox: "0 0 " + W + " " + H, id: "quality" }, box);
    var suites = [], pooled = {};
    rows.forEach(function (r) {
      if (suites.indexOf(r.suite) < 0) suites.push(r.suite);
      var p = pooled[r.episodes] || (pooled[r.episodes] = [0, 0]);
      p[0] += r.successes;
      p[1] += r.maps;
    });
    var e0 = Math.min.apply(null, rows.map(function (r) { return r.episodes; }));
    var e1 = Math.max.apply(null, rows.map(function (r) { return r.episodes; }));
    var X = function (e) { return L + ((W - L - R) * (e - e0)) / Math.max(1, e1 - e0); };
    var Y = function (v) { return T + (H - T - B) * (1 - v); };
    el("line", { x1: L, y1: T, x2: L, y2: H - B, class: "axis" }, s);
    el("line", { x1: L, y1: H - B, x2: W - R, y2: H - B, class: "axis" }, s);
    el("text", { x: 2, y: T + 4 }, s, "100%");
    el("text", { x: 2, y: H - B }, s, "0%");
    el("text", { x: L, y: H - 6 }, s, e0 + " episodes");
    el("text", { x: W - R, y: H - 6, "text-anchor": "end" }, s, String(e1));
    var colors = ["#2b6fd6", "#2a9d4b", "#d68a2b", "#8a4bd6", "#9a9a9a"];
    var lines = suites.map(function (name, k) {
      var p = rows.filter(function (r) { return r.suite === name; }).map(function (r) {
        return [r.episodes, r.successes / Math.max(1, r.maps)];
      });
      return [name, colors[k % colors.length], 1.2, p];
    });
    var all = Object.keys(pooled).map(Number).sort(function (a, b) { return a - b; });
    lines.push(["all suites pooled", "#d6402a", 2.2, all.map(function (e) { return [e, pooled[e][0] / Math.max(1, pooled[e][1])]; })]);
    var legend = el("div", { class: "legend" }, box);
    lines.forEach(function (c) {
      el("polyline", { points: c[3].map(function (p) { return X(p[0]).toFixed(1) + "," + Y(p[1]).toFixed(1); }).join(" "), fill: "none", stroke: c[1], "stroke-width": c[2] }, s);
      var item = el("span", { style: "color:" + c[1] + "; margin-right: 1em" }, legend, "\u25a0 ");
      el("span", { style: "color: initial" }, item, c[0] + " (" + Math.round(100 * c[3][c[3].length - 1][1]) + "% at the end)");
    });
  }

  // ---- a bench ------------------------------------------------------------------------

  function drawBench(bench) {
    var box = $("bench-panel");
    box.hidden = false;
    var defs = el("svg", { width: 0, height: 0, style: "position:absolute" }, box);
    var d = el("defs", {}, defs);
    var made = {};
    bench.suites.forEach(function (suite) {
      el("h2", {}, box, "suite " + suite.name + " (" + suite.maps + " maps, " + suite.time_limit + " s episodes)");
      el("div", { class: "muted" }, box, suite.note);
      suite.contenders.forEach(function (c) {
        el("h3", {}, box, c.name + ": " + c.summary);
        var grid = el("div", { class: "thumbs" }, box);
        c.items.forEach(function (it) {
          var m = D.maps[it.map];
          if (!made[it.map]) {
            drawMap(el("g", { id: "map-" + it.map }, d), m, false);
            made[it.map] = true;
          }
          var f = el("figure", { class: "thumb " + it.kind + (it.episode !== null ? " full" : ""), title: it.label }, grid);
          var s = el("svg", { viewBox: viewBox(m), preserveAspectRatio: "xMidYMid meet" }, f);
          el("use", { href: "#map-" + it.map }, s);
          el("polyline", { points: pts(it.path), class: "p" }, s);
          el("figcaption", {}, f, it.label);
          f.addEventListener("click", function () { openItem(it, c.name); });
        });
      });
    });
  }

  // A thumbnail's episode: the embedded one, or its trajectory alone.
  function openItem(it, who) {
    var k = it.episode;
    if (k === null) {
      var n = it.path.length / 2, x = [], y = [], th = [];
      for (var i = 0; i < n; i++) {
        x.push(it.path[2 * i]);
        y.push(it.path[2 * i + 1]);
        var j = Math.min(i + 1, n - 1), h = Math.max(0, j - 1);
        th.push(Math.atan2(it.path[2 * j + 1] - it.path[2 * h + 1], it.path[2 * j] - it.path[2 * h]));
      }
      D.episodes.push({
        title: it.label, map: it.map, controller: null, dt: it.time / Math.max(1, n - 1),
        outcome: it.outcome, x: x, y: y, theta: th, contact: "0".repeat(n), scan: null, branches: null,
        note: "Trajectory only (" + who + "): per-step data is embedded for a bounded number of episodes, see the note above.",
      });
      k = it.episode = D.episodes.length - 1;
    }
    drawTabs([k]);
    showEpisode(k, 0);
    $("player").scrollIntoView();
  }

  // ---- the page -----------------------------------------------------------------------

  function selftest() {
    var out = { kind: D.kind, episodes: D.episodes.length };
    try {
      if (D.kind === "bench") {
        var full = document.querySelector(".thumb.full");
        if (full) full.dispatchEvent(new MouseEvent("click", { bubbles: true }));
      }
      var slider = $("slider");
      var n = +slider.max + 1;
      var pos = function () {
        var r = $("robot-body").getBoundingClientRect();
        return [r.left + r.width / 2, r.top + r.height / 2];
      };
      slider.value = 0;
      slider.dispatchEvent(new Event("input", { bubbles: true }));
      var p0 = pos();
      slider.value = n - 1;
      slider.dispatchEvent(new Event("input", { bubbles: true }));
      var p1 = pos();
      for (var s = 0; s < n; s += Math.max(1, Math.floor(n / 40))) setStep(s);
      setStep(n - 1);
      var m = $("map").getScreenCTM();
      var mr = $("map").getBoundingClientRect();
      out.map_rect = [mr.left, mr.top, mr.width, mr.height];
      out.history_rows = document.querySelectorAll("#history tr").length - (D.run && D.run.history.length ? 1 : 0);
      out.thumbs = document.querySelectorAll(".thumb").length;
      out.steps = n;
      out.first_px = p0;
      out.last_px = p1;
      out.moved = Math.hypot(p1[0] - p0[0], p1[1] - p0[1]);
      out.ctm = [m.a, m.b, m.c, m.d, m.e, m.f];
      out.final_pose = [cur.ep.x[n - 1], cur.ep.y[n - 1], cur.ep.theta[n - 1]];
      out.beams_read = ($("beams-read").getAttribute("d").match(/M/g) || []).length;
      out.beams_other = ($("beams").getAttribute("d").match(/M/g) || []).length;
      out.plots = document.querySelectorAll("#plots .plot").length;
      out.quality_lines = document.querySelectorAll("#quality polyline").length;
      out.taken = document.querySelectorAll("#expr .taken").length;
      out.conditionals = $("conds").textContent;
    } catch (e) {
      window.gpcErrors.push("selftest: " + e + (e.stack ? " " + e.stack : ""));
    }
    out.errors = window.gpcErrors;
    var r = $("result");
    r.textContent = JSON.stringify(out);
    r.hidden = false;
  }

  function main() {
    var notes = $("notes");
    (D.notes || []).forEach(function (t) { el("div", {}, notes, t); });
    if (D.run) drawRun(D.run);
    if (D.bench) drawBench(D.bench);
    var args = hashArgs();
    if (D.kind !== "bench") {
      var all = D.episodes.map(function (_, i) { return i; });
      drawTabs(all);
      if (all.length) showEpisode(Math.min(+args.ep || 0, all.length - 1), args.step);
    } else if (args.ep !== undefined && D.episodes.length) {
      drawTabs([+args.ep]);
      showEpisode(Math.min(+args.ep, D.episodes.length - 1), args.step);
    }
    if (args.selftest) selftest();
  }

  main();
})();
