// peintre's replay player: one per part of the study, the runs overlaid on one canvas.
// Data: <script type="application/json" class="peintre-player-data"> (see peintre/viz/player.py).
// State for tests and teachers: window.peintrePlayers[i] with time(), setTime(t), pose(), frames(),
// play(), pause(), playing(), drawn().
// The same script serves the report (one run of it for the page) and a notebook (one run per output cell):
// each run starts the players not started yet, so a data element never gets two players.
// window.peintrePlayerKit = {Player, frameAt, el}: what player3d.js (the 3-D view) builds on.
(function () {
  "use strict";
  var SPEEDS = [0.25, 0.5, 1, 2, 4];
  var JOINT_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"];

  function frameAt(ts, t) {
    // largest index with ts[i] <= t (binary search), clamped to the run
    var lo = 0, hi = ts.length - 1;
    if (t <= ts[0]) return 0;
    if (t >= ts[hi]) return hi;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (ts[mid] <= t + 1e-12) lo = mid; else hi = mid;
    }
    return lo;
  }

  function el(tag, attrs, text) {
    var e = document.createElement(tag);
    for (var k in attrs) if (Object.prototype.hasOwnProperty.call(attrs, k)) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }

  function Player(root, data) {
    var self = this;
    this.data = data;
    this.t = 0;
    this.speed = 1;
    this.isPlaying = false;
    this.drawCount = 0;
    this.visible = data.runs.map(function () { return true; });
    this.ghosts = false;
    this.dt = data.runs[0].t.length > 1 ? (data.runs[0].t[data.runs[0].t.length - 1] - data.runs[0].t[0]) /
      (data.runs[0].t.length - 1) : 0.04;

    var bar = el("div", { "class": "pp-bar" });
    this.btnPlay = el("button", { type: "button", "class": "pp-play" }, "play");
    this.btnBack = el("button", { type: "button", "class": "pp-back", title: "one frame back" }, "◀|");
    this.btnFwd = el("button", { type: "button", "class": "pp-fwd", title: "one frame on" }, "|▶");
    this.slider = el("input", { type: "range", "class": "pp-slider", min: "0", max: String(data.duration),
                                step: String(this.dt), value: "0" });
    this.speedSel = el("select", { "class": "pp-speed", title: "playback speed" });
    SPEEDS.forEach(function (s) {
      var o = el("option", { value: String(s) }, s + "x");
      if (s === 1) o.selected = true;
      self.speedSel.appendChild(o);
    });
    this.clock = el("span", { "class": "pp-clock" }, "t = 0.000 s");
    var ghostLabel = el("label", { "class": "pp-ghost-label" });
    this.ghostBox = el("input", { type: "checkbox", "class": "pp-ghosts" });
    ghostLabel.appendChild(this.ghostBox);
    ghostLabel.appendChild(document.createTextNode(" ghosts"));
    this.seriesSel = el("select", { "class": "pp-series", title: "what the plot under the arm shows" });
    this.seriesSel.appendChild(el("option", { value: "key" }, "plot: " + data.plot_label));
    data.runs.forEach(function (run, i) {
      self.seriesSel.appendChild(el("option", { value: String(i) }, "plot: joint angles of " + run.id));
    });
    [this.btnBack, this.btnPlay, this.btnFwd, this.slider, this.speedSel, this.clock, ghostLabel,
     this.seriesSel].forEach(
      function (x) { bar.appendChild(x); });

    var legend = el("div", { "class": "pp-legend" });
    data.runs.forEach(function (run, i) {
      var lab = el("label", { style: "color:" + run.color });
      var box = el("input", { type: "checkbox", "class": "pp-run" });
      box.checked = true;
      box.addEventListener("change", function () { self.visible[i] = box.checked; self.draw(); });
      lab.appendChild(box);
      lab.appendChild(document.createTextNode(" " + run.id));
      legend.appendChild(lab);
    });

    this.canvas = el("canvas", { width: "560", height: "420", "class": "pp-arm" });
    this.plot = el("canvas", { width: "560", height: "170", "class": "pp-plot" });
    root.appendChild(bar);
    root.appendChild(legend);
    root.appendChild(this.canvas);
    root.appendChild(this.plot);

    this.btnPlay.addEventListener("click", function () { if (self.isPlaying) self.pause(); else self.play(); });
    this.btnBack.addEventListener("click", function () { self.step(-1); });
    this.btnFwd.addEventListener("click", function () { self.step(1); });
    this.slider.addEventListener("input", function () { self.pause(); self.setTime(parseFloat(self.slider.value)); });
    this.speedSel.addEventListener("change", function () { self.speed = parseFloat(self.speedSel.value); });
    this.ghostBox.addEventListener("change", function () { self.ghosts = self.ghostBox.checked; self.draw(); });
    this.seriesSel.addEventListener("change", function () { self.draw(); });
    // keyboard, once the player has the focus (click it): space plays or pauses, arrows step by one frame
    root.setAttribute("tabindex", "0");
    root.addEventListener("keydown", function (ev) {
      if (ev.target.tagName === "SELECT" || ev.target.tagName === "INPUT") return;
      if (ev.key === " ") { if (self.isPlaying) self.pause(); else self.play(); ev.preventDefault(); }
      else if (ev.key === "ArrowRight") { self.step(1); ev.preventDefault(); }
      else if (ev.key === "ArrowLeft") { self.step(-1); ev.preventDefault(); }
    });
    this.draw();
  }

  Player.prototype.time = function () { return this.t; };
  Player.prototype.playing = function () { return this.isPlaying; };
  Player.prototype.drawn = function () { return this.drawCount; };

  Player.prototype.setTime = function (t) {
    this.t = Math.max(0, Math.min(this.data.duration, t));
    this.slider.value = String(this.t);
    this.draw();
  };

  Player.prototype.step = function (k) {
    this.pause();
    var ts = this.data.runs[0].t, i = frameAt(ts, this.t) + k;
    i = Math.max(0, Math.min(ts.length - 1, i));
    this.setTime(ts[i]);
  };

  Player.prototype.frames = function () {
    // per run: the index and time of the frame shown
    var t = this.t, out = {};
    this.data.runs.forEach(function (run) {
      var i = frameAt(run.t, t);
      out[run.id] = { index: i, t: run.t[i] };
    });
    return out;
  };

  Player.prototype.pose = function () {
    // per run: the joint angles (rad) of the frame shown
    var t = this.t, out = {};
    this.data.runs.forEach(function (run) { out[run.id] = run.q[frameAt(run.t, t)]; });
    return out;
  };

  Player.prototype.play = function () {
    var self = this;
    if (this.isPlaying) return;
    if (this.t >= this.data.duration) this.t = 0;
    this.isPlaying = true;
    this.btnPlay.textContent = "pause";
    var last = null;
    function tick(now) {
      if (!self.isPlaying) return;
      if (last !== null) {
        var t = self.t + self.speed * (now - last) / 1000;
        if (t >= self.data.duration) { self.setTime(self.data.duration); self.pause(); return; }
        self.setTime(t);
      }
      last = now;
      self.raf = window.requestAnimationFrame(tick);
    }
    this.raf = window.requestAnimationFrame(tick);
  };

  Player.prototype.pause = function () {
    this.isPlaying = false;
    this.btnPlay.textContent = "play";
    if (this.raf) window.cancelAnimationFrame(this.raf);
  };

  Player.prototype.mapper = function () {
    var v = this.data.view, c = this.canvas, pad = 24;
    var sx = (c.width - 2 * pad) / Math.max(v[1] - v[0], 1e-9), sy = (c.height - 2 * pad) / Math.max(v[3] - v[2], 1e-9);
    var s = Math.min(sx, sy);
    var ox = pad + ((c.width - 2 * pad) - s * (v[1] - v[0])) / 2, oy = pad + ((c.height - 2 * pad) - s * (v[3] - v[2])) / 2;
    return function (x, y) { return [ox + s * (x - v[0]), c.height - (oy + s * (y - v[2]))]; };
  };

  function polyline(ctx, m, flat, stride, upto) {
    ctx.beginPath();
    for (var i = 0; i < upto; i++) {
      var p = m(flat[i][0 + stride[0]], flat[i][1 + stride[0]]);
      if (i === 0) ctx.moveTo(p[0], p[1]); else ctx.lineTo(p[0], p[1]);
    }
    ctx.stroke();
  }

  function drawArm(ctx, m, pts, color, alpha) {
    ctx.globalAlpha = alpha;
    ctx.strokeStyle = color;
    ctx.lineWidth = 5;
    ctx.lineCap = "round";
    ctx.beginPath();
    for (var j = 0; j < pts.length; j += 2) {
      var p = m(pts[j], pts[j + 1]);
      if (j === 0) ctx.moveTo(p[0], p[1]); else ctx.lineTo(p[0], p[1]);
    }
    ctx.stroke();
    ctx.fillStyle = "#ffffff";
    ctx.lineWidth = 1.5;
    for (var k = 0; k < pts.length - 2; k += 2) {
      var q = m(pts[k], pts[k + 1]);
      ctx.beginPath();
      ctx.arc(q[0], q[1], 3.5, 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
  }

  Player.prototype.drawArmView = function () {
    var ctx = this.canvas.getContext("2d"), m = this.mapper(), self = this, t = this.t;
    ctx.clearRect(0, 0, this.canvas.width, this.canvas.height);
    ctx.fillStyle = "#fbfcfe";
    ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    var base = m(0, 0);
    ctx.fillStyle = "#475266";
    ctx.fillRect(base[0] - 8, base[1], 16, 5);
    this.data.runs.forEach(function (run, r) {
      if (!self.visible[r]) return;
      var i = frameAt(run.t, t), n = run.pts[0].length;
      if (run.desired) {
        ctx.setLineDash([5, 4]);
        ctx.strokeStyle = "#9aa3b2";
        ctx.lineWidth = 1.2;
        polyline(ctx, m, run.desired, [0], run.desired.length);
        ctx.setLineDash([]);
      }
      ctx.strokeStyle = run.color;
      ctx.lineWidth = 1.6;
      polyline(ctx, m, run.pts, [n - 2], i + 1);
      if (self.ghosts) {
        var every = Math.max(1, Math.floor(run.t.length / 10));
        for (var g = 0; g < i; g += every) drawArm(ctx, m, run.pts[g], run.color, 0.18);
      }
      drawArm(ctx, m, run.pts[i], run.color, 1);
    });
  };

  Player.prototype.plotLines = function () {
    // what the plot shows: the part's key series of every visible run, or the joint angles of one run
    var d = this.data, self = this, mode = this.seriesSel.value;
    if (mode === "key") {
      var lines = [];
      d.runs.forEach(function (run, r) {
        if (self.visible[r] && run.plot_label === d.plot_label) lines.push({ t: run.t, y: run.y, color: run.color });
      });
      return { lines: lines, log: d.log, label: d.plot_label, names: [] };
    }
    var run = d.runs[parseInt(mode, 10)], n = run.q[0].length, out = [], names = [];
    for (var j = 0; j < n; j++) {
      out.push({ t: run.t, y: run.q.map(function (row) { return row[j]; }), color: JOINT_COLORS[j % JOINT_COLORS.length] });
      names.push("q" + (j + 1));
    }
    return { lines: out, log: false, label: "joint angles of " + run.id + " (rad)", names: names };
  };

  Player.prototype.drawPlot = function () {
    var c = this.plot, ctx = c.getContext("2d"), d = this.data, what = this.plotLines(), log = what.log;
    var L = 56, R = 10, T = 10, B = 26, W = c.width - L - R, H = c.height - T - B;
    ctx.clearRect(0, 0, c.width, c.height);
    ctx.fillStyle = "#ffffff";
    ctx.fillRect(0, 0, c.width, c.height);
    var lo = Infinity, hi = -Infinity;
    what.lines.forEach(function (line) {
      line.y.forEach(function (v) {
        var y = log ? Math.log10(v) : v;
        if (y < lo) lo = y;
        if (y > hi) hi = y;
      });
    });
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-12) { hi = lo + 1; }
    function X(t) { return L + W * t / Math.max(d.duration, 1e-12); }
    function Y(v) { var y = log ? Math.log10(v) : v; return T + H * (1 - (y - lo) / (hi - lo)); }
    ctx.strokeStyle = "#c9d0db";
    ctx.lineWidth = 1;
    ctx.strokeRect(L, T, W, H);
    ctx.fillStyle = "#475266";
    ctx.font = "11px sans-serif";
    ctx.fillText(log ? "1e" + hi.toFixed(0) : hi.toPrecision(3), 4, T + 10);
    ctx.fillText(log ? "1e" + lo.toFixed(0) : lo.toPrecision(3), 4, T + H);
    ctx.fillText("0", L - 3, T + H + 14);
    ctx.fillText(d.duration.toFixed(1) + " s", L + W - 30, T + H + 14);
    ctx.fillText(what.label + (log ? ", log scale" : ""), L + 30, T + H + 14);
    what.names.forEach(function (name, j) {
      ctx.fillStyle = what.lines[j].color;
      ctx.fillText(name, L + 8 + 28 * j, T + 12);
    });
    what.lines.forEach(function (line) {
      ctx.strokeStyle = line.color;
      ctx.lineWidth = 1.4;
      ctx.beginPath();
      for (var i = 0; i < line.t.length; i++) {
        var px = X(line.t[i]), py = Y(line.y[i]);
        if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
      }
      ctx.stroke();
    });
    ctx.strokeStyle = "#b00020";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.moveTo(X(this.t), T);
    ctx.lineTo(X(this.t), T + H);
    ctx.stroke();
  };

  Player.prototype.draw = function () {
    this.drawArmView();
    this.drawPlot();
    this.clock.textContent = "t = " + this.t.toFixed(3) + " s";
    this.drawCount += 1;
  };

  window.peintrePlayerKit = { Player: Player, frameAt: frameAt, el: el };

  function init() {
    // players whose element left the page (a notebook cell run again) are dropped
    var players = (window.peintrePlayers || []).filter(function (p) { return p.canvas.isConnected; });
    window.peintrePlayers = players;
    var nodes = document.querySelectorAll("script.peintre-player-data:not([data-started])");
    for (var i = 0; i < nodes.length; i++) {
      var root = document.getElementById(nodes[i].getAttribute("data-target"));
      if (!root) continue;
      nodes[i].setAttribute("data-started", "");
      var nojs = root.querySelector(".pp-nojs");
      if (nojs) nojs.parentNode.removeChild(nojs);
      players.push(new Player(root, JSON.parse(nodes[i].textContent)));
    }
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init);
  else init();
})();
