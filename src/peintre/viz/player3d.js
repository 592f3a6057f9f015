// peintre's 3-D replay player: the runs of a spatial part in one 3-D view that the reader orbits and zooms.
// Data: <script type="application/json" class="peintre-player3d-data"> (see peintre/viz/player3d.py).
// It extends player.js's Player (run player.js first): same controls, legend, ghosts, plot and keys; only
// the view differs, drawn by a small renderer on a 2-D canvas (perspective camera, painter's order).
// State for tests: window.peintrePlayers3d[i] has the Player's time(), setTime(t), pose(), frames(), play(),
// pause(), playing(), drawn(), and camera() {view, proj (row-major 4x4 as 16 numbers), width, height,
// azimuth, elevation, distance, center}, orbit(dAz, dEl), zoom(factor), resetView(), project([x, y, z]) ->
// [column, row, w], tipScreen() -> {run id: [column, row]} of the frame shown (also the canvas's
// data-tip-screen attribute, as JSON).
(function () {
  "use strict";
  var kit = window.peintrePlayerKit;
  if (!kit) return;
  var Player = kit.Player, frameAt = kit.frameAt, el = kit.el;
  var BG = "#fbfcfe", AXIS_COLORS = ["#d62728", "#2ca02c", "#1f77b4"], EL_MAX = 89 * Math.PI / 180;

  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function unit(a) { var n = Math.sqrt(dot(a, a)) || 1; return [a[0] / n, a[1] / n, a[2] / n]; }
  function mul(A, B) {
    var C = new Array(16);
    for (var i = 0; i < 4; i++) for (var j = 0; j < 4; j++) {
      var s = 0;
      for (var k = 0; k < 4; k++) s += A[4 * i + k] * B[4 * k + j];
      C[4 * i + j] = s;
    }
    return C;
  }
  function shade(hex, f) {
    // f > 0 towards white, f < 0 towards black
    var n = parseInt(hex.slice(1), 16), c = [(n >> 16) & 255, (n >> 8) & 255, n & 255];
    var out = c.map(function (v) { return Math.round(f >= 0 ? v + (255 - v) * f : v * (1 + f)); });
    return "rgb(" + out.join(",") + ")";
  }
  function niceStep(x) {
    var p = Math.pow(10, Math.floor(Math.log10(x))), m = x / p;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  }

  function Player3D(root, data) {
    this.resetCamera(data.view);
    Player.call(this, root, data);
    var self = this, c = this.canvas;
    c.className = "pp-arm3d";
    c.style.cursor = "grab";
    c.style.touchAction = "none";
    this.btnView = el("button", { type: "button", "class": "pp-view", title: "back to the view that fits the arm" },
                      "reset view");
    root.querySelector(".pp-bar").appendChild(this.btnView);
    this.btnView.addEventListener("click", function () { self.resetView(); });
    var drag = null;
    c.addEventListener("pointerdown", function (ev) {
      drag = [ev.clientX, ev.clientY];
      if (c.setPointerCapture) c.setPointerCapture(ev.pointerId);
      c.style.cursor = "grabbing";
    });
    c.addEventListener("pointermove", function (ev) {
      if (!drag) return;
      self.orbit(-(ev.clientX - drag[0]) * 0.01, (ev.clientY - drag[1]) * 0.01);
      drag = [ev.clientX, ev.clientY];
    });
    function end() { drag = null; c.style.cursor = "grab"; }
    c.addEventListener("pointerup", end);
    c.addEventListener("pointercancel", end);
    c.addEventListener("wheel", function (ev) {
      ev.preventDefault();
      self.zoom(Math.exp(ev.deltaY * 0.001));
    }, { passive: false });
    c.addEventListener("dblclick", function () { self.resetView(); });
  }
  Player3D.prototype = Object.create(Player.prototype);
  Player3D.prototype.constructor = Player3D;

  Player3D.prototype.resetCamera = function (v) {
    this.cam = { az: v.azimuth, el: v.elevation, dist: v.distance, center: v.center.slice() };
  };
  Player3D.prototype.resetView = function () { this.resetCamera(this.data.view); this.draw(); };
  Player3D.prototype.orbit = function (dAz, dEl) {
    this.cam.az += dAz;
    this.cam.el = Math.max(-EL_MAX, Math.min(EL_MAX, this.cam.el + dEl));
    this.draw();
  };
  Player3D.prototype.zoom = function (f) {
    var r = this.data.view.radius;
    this.cam.dist = Math.max(0.3 * r, Math.min(30 * r, this.cam.dist * f));
    this.draw();
  };

  Player3D.prototype.camera = function () {
    // the same matrices as peintre.viz.player3d.camera_matrices
    var cam = this.cam, v = this.data.view, W = this.canvas.width, H = this.canvas.height;
    var ce = Math.cos(cam.el), c = cam.center;
    var eye = [c[0] + cam.dist * ce * Math.cos(cam.az), c[1] + cam.dist * ce * Math.sin(cam.az),
               c[2] + cam.dist * Math.sin(cam.el)];
    var f = unit(sub(c, eye)), s = unit(cross(f, [0, 0, 1])), u = cross(s, f);
    var view = [s[0], s[1], s[2], -dot(s, eye), u[0], u[1], u[2], -dot(u, eye),
                -f[0], -f[1], -f[2], dot(f, eye), 0, 0, 0, 1];
    var near = 0.01 * cam.dist, far = cam.dist + 20 * v.radius, g = 1 / Math.tan(v.fovy / 2);
    var proj = [g * H / W, 0, 0, 0, 0, g, 0, 0, 0, 0, (far + near) / (near - far), 2 * far * near / (near - far),
                0, 0, -1, 0];
    return { view: view, proj: proj, width: W, height: H, azimuth: cam.az, elevation: cam.el,
             distance: cam.dist, center: c.slice(), near: near, g: g };
  };

  Player3D.prototype.projector = function () {
    var cm = this.camera(), M = mul(cm.proj, cm.view), W = cm.width, H = cm.height, near = cm.near;
    var pix = cm.g * H / 2;  // pixels per metre at depth 1
    var fn = function (x, y, z) {
      var cw = M[12] * x + M[13] * y + M[14] * z + M[15];
      var cx = M[0] * x + M[1] * y + M[2] * z + M[3], cy = M[4] * x + M[5] * y + M[6] * z + M[7];
      return [(cx / cw + 1) * W / 2, (1 - cy / cw) * H / 2, cw];
    };
    fn.near = near;
    fn.pix = pix;
    return fn;
  };

  Player3D.prototype.project = function (p) { return this.projector()(p[0], p[1], p[2]); };

  Player3D.prototype.tipScreen = function () {
    var P = this.projector(), t = this.t, out = {};
    this.data.runs.forEach(function (run) {
      var row = run.pts[frameAt(run.t, t)], n = row.length, s = P(row[n - 3], row[n - 2], row[n - 1]);
      out[run.id] = [s[0], s[1]];
    });
    return out;
  };

  function line3(ctx, P, a, b) {
    var p = P(a[0], a[1], a[2]), q = P(b[0], b[1], b[2]);
    if (p[2] <= P.near || q[2] <= P.near) return;
    ctx.moveTo(p[0], p[1]);
    ctx.lineTo(q[0], q[1]);
  }

  function path3(ctx, P, rows, off, upto) {
    // the polyline of points rows[i][off .. off+2], i < upto (broken where a point is behind the camera)
    ctx.beginPath();
    var pen = false;
    for (var i = 0; i < upto; i++) {
      var r = rows[i], s = P(r[off], r[off + 1], r[off + 2]);
      if (s[2] <= P.near) { pen = false; continue; }
      if (pen) ctx.lineTo(s[0], s[1]); else ctx.moveTo(s[0], s[1]);
      pen = true;
    }
    ctx.stroke();
  }

  Player3D.prototype.drawGround = function (ctx, P) {
    var v = this.data.view, z = v.ground, c = v.center, half = 1.3 * v.radius, step = niceStep(half / 4);
    var x0 = Math.floor((c[0] - half) / step) * step, x1 = Math.ceil((c[0] + half) / step) * step;
    var y0 = Math.floor((c[1] - half) / step) * step, y1 = Math.ceil((c[1] + half) / step) * step;
    ctx.strokeStyle = "#dfe4ec";
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (var x = x0; x <= x1 + 1e-9; x += step) line3(ctx, P, [x, y0, z], [x, y1, z]);
    for (var y = y0; y <= y1 + 1e-9; y += step) line3(ctx, P, [x0, y, z], [x1, y, z]);
    ctx.stroke();
    var L = 0.25 * v.radius, o = P(0, 0, 0);
    ctx.font = "11px sans-serif";
    for (var k = 0; k < 3; k++) {
      var e = [0, 0, 0];
      e[k] = L;
      var s = P(e[0], e[1], e[2]);
      if (o[2] <= P.near || s[2] <= P.near) continue;
      ctx.strokeStyle = AXIS_COLORS[k];
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.moveTo(o[0], o[1]);
      ctx.lineTo(s[0], s[1]);
      ctx.stroke();
      ctx.fillStyle = AXIS_COLORS[k];
      ctx.fillText("xyz"[k], s[0] + 3, s[1] - 3);
    }
    ctx.fillStyle = "#8a93a3";
    ctx.fillText("grid " + (+step.toPrecision(3)) + " m", 8, this.canvas.height - 8);
  };

  Player3D.prototype.armItems = function (P, run, i, items) {
    // the solids of one pose as items {w (depth), draw(ctx)} for the painter's sort
    var row = run.pts[i], ax = run.axes[i], n = row.length / 3, rad = this.data.view.link_radius;
    var color = run.color, pts = [], k;
    for (k = 0; k < n; k++) pts.push(P(row[3 * k], row[3 * k + 1], row[3 * k + 2]));
    function visible(s) { return s[2] > P.near; }
    for (k = 0; k + 1 < n; k++) {
      var a = pts[k], b = pts[k + 1];
      if (!visible(a) || !visible(b)) continue;
      if (Math.abs(a[0] - b[0]) + Math.abs(a[1] - b[1]) < 0.5 && k + 1 < n - 1) continue;  // coincident origins
      (function (a, b, k) {
        var w = (a[2] + b[2]) / 2, px = 2 * rad * P.pix / w;
        items.push({ w: w, draw: function (ctx) {
          // a cylinder seen from the side: the body, a darker rim and a light stripe (lit from the viewer)
          ctx.lineCap = "round";
          ctx.strokeStyle = shade(color, -0.35);
          ctx.lineWidth = px + 2;
          ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
          ctx.strokeStyle = k === 0 ? "#475266" : color;
          ctx.lineWidth = px;
          ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
          ctx.strokeStyle = shade(k === 0 ? "#475266" : color, 0.45);
          ctx.lineWidth = Math.max(1, px * 0.3);
          ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
        } });
      })(a, b, k);
    }
    for (k = 1; k < n - 1; k++) {
      var p = pts[k];
      if (!visible(p)) continue;
      (function (p, k) {
        var o = [row[3 * k], row[3 * k + 1], row[3 * k + 2]], e = [ax[3 * (k - 1)], ax[3 * (k - 1) + 1], ax[3 * (k - 1) + 2]];
        var h = 1.9 * rad, a = P(o[0] - h * e[0], o[1] - h * e[1], o[2] - h * e[2]);
        var b = P(o[0] + h * e[0], o[1] + h * e[1], o[2] + h * e[2]), r = 1.6 * rad * P.pix / p[2];
        items.push({ w: p[2] - 1.6 * rad, draw: function (ctx) {  // sorted by the sphere's near side
          // the joint: a shaded sphere and its axis through it
          var g = ctx.createRadialGradient(p[0] - r / 3, p[1] - r / 3, r / 6, p[0], p[1], r);
          g.addColorStop(0, "#ffffff");
          g.addColorStop(1, shade(color, -0.15));
          ctx.fillStyle = g;
          ctx.strokeStyle = shade(color, -0.5);
          ctx.lineWidth = 1;
          ctx.beginPath(); ctx.arc(p[0], p[1], Math.max(r, 1.5), 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
          if (a[2] > P.near && b[2] > P.near) {
            ctx.strokeStyle = "#1d2430";
            ctx.lineCap = "butt";
            ctx.lineWidth = Math.max(1.2, 0.35 * r);
            ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
          }
        } });
      })(p, k);
    }
    var tip = pts[n - 1];
    if (visible(tip)) {
      items.push({ w: tip[2] - 2 * rad, draw: function (ctx) {
        ctx.fillStyle = color;
        ctx.strokeStyle = "#ffffff";
        ctx.lineWidth = 1.5;
        ctx.beginPath(); ctx.arc(tip[0], tip[1], 4.5, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
      } });
    }
  };

  function ghost(ctx, P, row, color) {
    ctx.globalAlpha = 0.2;
    ctx.strokeStyle = color;
    ctx.lineWidth = 3;
    ctx.lineCap = "round";
    ctx.beginPath();
    var pen = false;
    for (var k = 0; k < row.length; k += 3) {
      var s = P(row[k], row[k + 1], row[k + 2]);
      if (s[2] <= P.near) { pen = false; continue; }
      if (pen) ctx.lineTo(s[0], s[1]); else ctx.moveTo(s[0], s[1]);
      pen = true;
    }
    ctx.stroke();
    ctx.globalAlpha = 1;
  }

  Player3D.prototype.drawArmView = function () {
    var ctx = this.canvas.getContext("2d"), P = this.projector(), self = this, t = this.t, items = [];
    ctx.clearRect(0, 0, this.canvas.width, this.canvas.height);
    ctx.fillStyle = BG;
    ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    this.drawGround(ctx, P);
    this.data.runs.forEach(function (run, r) {
      if (!self.visible[r]) return;
      var i = frameAt(run.t, t), n = run.pts[0].length;
      if (run.desired) {
        ctx.setLineDash([5, 4]);
        ctx.strokeStyle = "#9aa3b2";
        ctx.lineWidth = 1.2;
        path3(ctx, P, run.desired, 0, run.desired.length);
        ctx.setLineDash([]);
      }
      ctx.strokeStyle = run.color;
      ctx.lineWidth = 1.6;
      path3(ctx, P, run.pts, n - 3, i + 1);
      if (self.ghosts) {
        var every = Math.max(1, Math.floor(run.t.length / 10));
        for (var g = 0; g < i; g += every) ghost(ctx, P, run.pts[g], run.color);
      }
      self.armItems(P, run, i, items);
    });
    items.sort(function (a, b) { return b.w - a.w; });  // far first
    items.forEach(function (it) { it.draw(ctx); });
    ctx.lineCap = "butt";
    this.canvas.setAttribute("data-tip-screen", JSON.stringify(this.tipScreen()));
  };

  function init() {
    var players = (window.peintrePlayers3d || []).filter(function (p) { return p.canvas.isConnected; });
    window.peintrePlayers3d = players;
    var nodes = document.querySelectorAll("script.peintre-player3d-data:not([data-started])");
    for (var i = 0; i < nodes.length; i++) {
      var root = document.getElementById(nodes[i].getAttribute("data-target"));
      if (!root) continue;
      nodes[i].setAttribute("data-started", "");
      var nojs = root.querySelector(".pp-nojs");
      if (nojs) nojs.parentNode.removeChild(nojs);
      players.push(new Player3D(root, JSON.parse(nodes[i].textContent)));
    }
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", init);
  else init();
})();
