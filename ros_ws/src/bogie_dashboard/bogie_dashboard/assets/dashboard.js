// Bogie fatigue dashboard: renders the server's snapshots (server-sent events, /events).
//
// Memory stays flat however long the page runs: every DOM and SVG element is made once
// (hotspot rows again only when the set of hotspots changes) and then only its text or
// attributes are set; the update-rate meter is a fixed ring of timestamps.
// Units: snapshots are SI (Pa, N, m, s); shown as MPa, kN, km, km/h, h.
"use strict";

(function () {
  const SVGNS = "http://www.w3.org/2000/svg";
  const STALE_AFTER_S = 5;
  const DIAGNOSTIC_ROWS = 12;
  const FORCE_COLOURS = ["#60a5fa", "#34c17b", "#f0b429", "#c084fc", "#f472b6", "#2dd4bf", "#fb923c", "#a3e635"];

  const $ = (id) => document.getElementById(id);
  function el(tag, cls, parent, ns) {
    const node = ns ? document.createElementNS(ns, tag) : document.createElement(tag);
    if (cls) node.setAttribute("class", cls);
    if (parent) parent.appendChild(node);
    return node;
  }
  function setText(node, text) { if (node.textContent !== text) node.textContent = text; }
  function setAttr(node, name, value) { if (node.getAttribute(name) !== value) node.setAttribute(name, value); }
  // Non-finite numbers come as "Infinity"/"-Infinity" (JSON has none) and NaN as null.
  function num(v) { return v === null || v === undefined ? NaN : Number(v); }

  // ---- number formatting -------------------------------------------------------------
  function sig(x, digits) {
    if (!isFinite(x)) return isNaN(x) ? "–" : (x > 0 ? "∞" : "−∞");
    if (x === 0) return "0";
    const a = Math.abs(x);
    if (a >= 1e-3 && a < 1e6) {
      const decimals = Math.max(0, digits - 1 - Math.floor(Math.log10(a)));
      return x.toFixed(Math.min(decimals, 6));
    }
    return x.toExponential(digits - 1).replace("e+", "e");
  }
  function grouped(x) {  // 12 300 000 (3 significant digits, thin-space groups)
    if (!isFinite(x)) return isNaN(x) ? "–" : "∞";
    if (Math.abs(x) < 1000) return sig(x, 3);
    if (Math.abs(x) >= 1e12) return x.toExponential(2).replace("e+", "e");
    const rounded = Number(x.toPrecision(3));
    return Math.round(rounded).toString().replace(/\B(?=(\d{3})+(?!\d))/g, "\u2009");
  }
  function percent(fraction) {
    if (!isFinite(fraction)) return "–";
    const p = fraction * 100;
    return (p !== 0 && Math.abs(p) < 0.01 ? p.toExponential(2).replace("e+", "e") : p.toFixed(2)) + " %";
  }
  function duration(s) {
    if (!isFinite(s)) return "–";
    const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = Math.floor(s % 60);
    return (h ? h + " h " : "") + (h || m ? m + " min " : "") + sec + " s";
  }
  function age(s) {
    if (s === null || s === undefined) return "never";
    return s < 1 ? "now" : sig(s, 2) + " s ago";
  }
  function severity(fraction) {
    if (!(fraction < 1)) return isNaN(fraction) ? "ok" : "over";
    return fraction >= 0.8 ? "crit" : fraction >= 0.5 ? "warn" : "ok";
  }

  // ---- update-rate meter -------------------------------------------------------------
  const RING = 32;
  const stats = { frames: 0, renders: 0, ratePerS: 0, lastFrameId: null, times: new Float64Array(RING) };
  window.bogieDashboard = stats;  // read by the browser test
  function countRender() {
    const now = performance.now();
    stats.times[stats.renders % RING] = now;
    stats.renders += 1;
    const n = Math.min(stats.renders, RING);
    if (n >= 2) {
      const oldest = stats.times[(stats.renders - n) % RING];
      stats.ratePerS = (n - 1) / ((now - oldest) / 1000);
    }
  }

  // ---- SVG time plot with min/max envelopes -------------------------------------------
  class Plot {
    constructor(svg, nSeriesMax) {
      const box = svg.viewBox.baseVal;
      this.w = box.width; this.h = box.height;
      this.left = 52; this.right = 8; this.top = 8; this.bottom = 22;
      this.grid = []; this.labels = [];
      for (let i = 0; i < 7; i++) {
        this.grid.push(el("line", "grid-line", svg, SVGNS));
        const t = el("text", "tick", svg, SVGNS);
        t.setAttribute("text-anchor", "end");
        t.setAttribute("dominant-baseline", "middle");
        this.labels.push(t);
      }
      this.xLabels = [];
      for (let i = 0; i < 5; i++) {
        const t = el("text", "tick", svg, SVGNS);
        t.setAttribute("text-anchor", i === 0 ? "start" : i === 4 ? "end" : "middle");
        t.setAttribute("y", String(this.h - 6));
        this.xLabels.push(t);
      }
      this.zero = el("line", "zero-line", svg, SVGNS);
      this.series = [];
      for (let i = 0; i < nSeriesMax; i++) {
        const p = el("polygon", "series", svg, SVGNS);
        this.series.push(p);
      }
      this.empty = el("text", "empty", svg, SVGNS);
      this.empty.setAttribute("x", String(this.w / 2));
      this.empty.setAttribute("y", String(this.h / 2));
      this.empty.setAttribute("text-anchor", "middle");
    }

    static niceStep(span, n) {
      const raw = span / n, mag = Math.pow(10, Math.floor(Math.log10(raw)));
      const f = raw / mag;
      return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 2.5 ? 2.5 : f <= 5 ? 5 : 10) * mag;
    }

    // t: times [s] relative to the newest sample (<= 0); mins/maxs: arrays per series, scaled.
    update(windowS, t, mins, maxs, colours, emptyText) {
      const visible = t && t.length ? mins.length : 0;
      setText(this.empty, visible ? "" : emptyText);
      let lo = Infinity, hi = -Infinity;
      for (let s = 0; s < visible; s++) {
        for (let i = 0; i < t.length; i++) {
          if (mins[s][i] !== null && mins[s][i] < lo) lo = mins[s][i];
          if (maxs[s][i] !== null && maxs[s][i] > hi) hi = maxs[s][i];
        }
      }
      if (!(hi >= lo)) { lo = -1; hi = 1; }
      if (hi - lo < 1e-9 * Math.max(1, Math.abs(hi))) { lo -= 1; hi += 1; }
      const step = Plot.niceStep(hi - lo, 4);
      lo = Math.floor(lo / step) * step; hi = Math.ceil(hi / step) * step;
      const x0 = this.left, x1 = this.w - this.right, y0 = this.top, y1 = this.h - this.bottom;
      const xs = (tt) => x0 + (x1 - x0) * (1 + tt / windowS);
      const ys = (v) => y1 - (y1 - y0) * (v - lo) / (hi - lo);
      for (let i = 0; i < this.grid.length; i++) {
        const v = lo + i * step, line = this.grid[i], label = this.labels[i];
        const show = visible && v <= hi + step * 1e-6;
        const y = show ? ys(v).toFixed(1) : "-10";
        setAttr(line, "x1", String(x0)); setAttr(line, "x2", String(x1));
        setAttr(line, "y1", y); setAttr(line, "y2", y);
        setAttr(label, "x", String(x0 - 5)); setAttr(label, "y", y);
        setText(label, show ? sig(Math.abs(v) < step * 1e-6 ? 0 : v, 3) : "");
      }
      for (let i = 0; i < this.xLabels.length; i++) {
        const tt = -windowS + i * windowS / (this.xLabels.length - 1);
        setAttr(this.xLabels[i], "x", xs(tt).toFixed(1));
        const rounded = Math.abs(tt) >= 2 ? tt.toFixed(0) : tt.toFixed(1);
        setText(this.xLabels[i], tt === 0 ? "now" : rounded.replace("-", "\u2212") + " s");
      }
      const zeroShown = visible && lo < 0 && hi > 0;
      const zy = zeroShown ? ys(0).toFixed(1) : "-10";
      setAttr(this.zero, "x1", String(x0)); setAttr(this.zero, "x2", String(x1));
      setAttr(this.zero, "y1", zy); setAttr(this.zero, "y2", zy);
      for (let s = 0; s < this.series.length; s++) {
        const poly = this.series[s];
        if (s >= visible) { setAttr(poly, "points", ""); continue; }
        const up = [], down = [];
        for (let i = 0; i < t.length; i++) {
          if (mins[s][i] === null || maxs[s][i] === null || -t[i] > windowS) continue;
          const x = xs(t[i]).toFixed(1);
          up.push(x + "," + ys(maxs[s][i]).toFixed(1));
          down.push(x + "," + ys(mins[s][i]).toFixed(1));
        }
        down.reverse();
        poly.setAttribute("points", up.join(" ") + " " + down.join(" "));
        setAttr(poly, "stroke", colours[s]); setAttr(poly, "fill", colours[s]);
      }
    }
  }

  function scaled(series, factor) {
    const out = new Array(series.length);
    for (let i = 0; i < series.length; i++) out[i] = series[i] === null ? null : series[i] * factor;
    return out;
  }

  // ---- hotspot bars ------------------------------------------------------------------
  let hotspotSet = null;
  const hotspotRows = [];
  function buildHotspots(hotspots) {
    const box = $("hotspots");
    while (box.firstChild) box.removeChild(box.firstChild);
    hotspotRows.length = 0;
    // A state without hotspots: none accepted since the start or a reset (docs/conventions.md).
    if (!hotspots.length) {
      el("p", "muted", box).textContent = "no hotspots: no stress block since the start or the last reset";
    }
    for (const h of hotspots) {
      const row = el("div", "hotspot", box);
      const name = el("div", "name", row);
      const label = el("span", "", name);
      label.textContent = h.label || h.key;
      name.title = h.key;
      el("span", "badge", name).textContent = "CRITICAL";
      const track = el("div", "track", row);
      const fill = el("div", "fill sev-ok", track);
      const pct = el("span", "pct", track);
      const detail = el("div", "detail", row);
      hotspotRows.push({ row, fill, pct, detail });
    }
  }

  function renderFatigue(f) {
    if (!f) return;
    const keys = f.hotspots.map((h) => h.key + "|" + h.label).join(";");
    if (keys !== hotspotSet) { buildHotspots(f.hotspots); hotspotSet = keys; }
    f.hotspots.forEach((h, i) => {
      const r = hotspotRows[i], fraction = num(h.fraction), sev = severity(fraction);
      r.row.classList.toggle("critical", i === f.critical_index);
      setAttr(r.fill, "class", "fill sev-" + sev);
      const width = (Math.min(Math.max(fraction, 0), 1) * 100).toFixed(3) + "%";
      if (r.fill.style.width !== width) r.fill.style.width = width;
      setText(r.pct, percent(fraction));
      setText(r.detail, "D " + sig(num(h.damage), 3) + " · " + sig(num(h.rate_per_km), 2) + " /km · "
        + sig(num(h.rate_per_hour), 2) + " /h · life " + grouped(num(h.life_km)) + " km, "
        + grouped(num(h.life_hours)) + " h");
    });
    setText($("hotspots-shown"), f.hotspots.length < f.hotspots_total
      ? "the " + f.hotspots.length + " most damaged of " + String(f.hotspots_total) + " hotspots"
      : String(f.hotspots_total) + " hotspots");
    setText($("model"), f.sn_curve + (f.mean_stress_model ? " · " + f.mean_stress_model : ""));
    setText($("elapsed"), duration(num(f.elapsed_s)));
    setText($("frame-id"), f.frame_id || "");
    setText($("blocks-accepted"), String(f.blocks_accepted));
    setText($("blocks-rejected"), String(f.blocks_rejected));
    setText($("sequence-gaps"), String(f.sequence_gaps));
    setAttr($("blocks-rejected"), "class", f.blocks_rejected ? "sev-warn" : "");
    setAttr($("sequence-gaps"), "class", f.sequence_gaps ? "sev-warn" : "");
    // The run identity of the last accepted force block (FatigueState.last_*): a restarted
    // source shows here as a new run.
    setText($("stream-identity"), f.last_run_id
      ? f.last_source_name + " · " + f.last_run_id + " · " + String(f.last_sequence) : "–");
    const c = f.hotspots[f.critical_index];
    const big = $("critical-damage");
    if (!c) {  // no hotspots (yet): nothing is critical, and no old numbers stay on the page
      for (const id of ["critical-damage", "critical-label", "critical-d", "critical-life-km", "critical-life-h",
        "critical-rate-km", "critical-rate-h"]) setText($(id), "–");
      setAttr(big, "class", "");
      for (const name of ["data-value", "data-fraction", "data-key"]) setAttr(big, name, "");
      setAttr(big, "data-stamp", String(f.stamp_s));
      return;
    }
    const fraction = num(c.fraction);
    setText(big, percent(fraction));
    setAttr(big, "class", "sev-" + severity(fraction));
    setAttr(big, "data-value", String(num(c.damage)));
    setAttr(big, "data-fraction", String(fraction));
    setAttr(big, "data-stamp", String(f.stamp_s));
    setAttr(big, "data-key", c.key);
    setText($("critical-label"), c.label || c.key);
    setText($("critical-dcrit"), sig(f.critical_damage, 3));
    setText($("critical-d"), sig(num(c.damage), 4));
    setText($("critical-life-km"), grouped(num(c.life_km)));
    setText($("critical-life-h"), grouped(num(c.life_hours)));
    setText($("critical-rate-km"), sig(num(c.rate_per_km) * 1000, 3));
    setText($("critical-rate-h"), sig(num(c.rate_per_hour), 3));
  }

  // ---- health ------------------------------------------------------------------------
  const diagRows = [], topicRows = {};
  function buildHealth() {
    const body = $("diagnostics");
    for (let i = 0; i < DIAGNOSTIC_ROWS; i++) {
      const tr = el("tr", "hidden", body);
      const level = el("span", "chip", el("td", "", tr));
      diagRows.push({ tr, level, name: el("td", "", tr), message: el("td", "", tr), values: el("td", "values", tr) });
    }
  }

  function renderHealth(diagnostics, topics) {
    diagRows.forEach((r, i) => {
      const d = diagnostics[i];
      setAttr(r.tr, "class", d ? "" : "hidden");
      if (!d) return;
      setAttr(r.level, "class", "chip lvl-" + d.level);
      setText(r.level, d.level_name);
      setText(r.name, d.name);
      setText(r.message, d.message);
      setText(r.values, d.values.map((kv) => kv[0] + " = " + kv[1]).join(" · "));
    });
    const rec = diagnostics.find((d) => /record/i.test(d.name));
    setAttr($("recorder-level"), "class", "chip lvl-" + (rec ? rec.level : "none"));
    setText($("recorder-level"), rec ? rec.level_name : "–");
    setText($("recorder-message"), rec ? rec.message : "no recorder status on /diagnostics");
    // recorder_node reports its MCAP file as "file_path" (any other *file*/*path* key will do).
    const file = rec && (rec.values.find((kv) => kv[0] === "file_path")
      || rec.values.find((kv) => /file|path/i.test(kv[0])));
    setText($("recorder-file"), file ? file[1] : "–");
    // One row per topic the server counts (each bogie's three and /diagnostics), made once;
    // "dropped": blocks the dashboard never saw (gaps in their sequence numbers).
    for (const name of Object.keys(topics)) {
      if (!topicRows[name]) {
        const tr = el("tr", "", $("topics"));
        el("td", "mono", tr).textContent = name;
        topicRows[name] = { count: el("td", "", tr), dropped: el("td", "", tr), age: el("td", "", tr) };
      }
      setText(topicRows[name].count, String(topics[name].count));
      setText(topicRows[name].dropped, String(topics[name].dropped || 0));
      setText(topicRows[name].age, age(topics[name].age_s));
    }
  }

  // ---- bogie selector (several bogies: bogie run --bogies, two_bogies.launch.xml) -------
  let bogieNames = null, selectedBogie = null, lastSnap = null;
  const bogieButtons = {};
  function selectBogie(bogies) {
    const names = bogies.map((b) => b.name), key = names.join(",");
    if (key !== bogieNames) {
      bogieNames = key;
      const nav = $("bogies");
      while (nav.firstChild) nav.removeChild(nav.firstChild);
      for (const name of Object.keys(bogieButtons)) delete bogieButtons[name];
      for (const name of names) {
        const button = el("button", "bogie", nav);
        button.type = "button";
        button.textContent = name;
        button.addEventListener("click", () => { selectedBogie = name; if (lastSnap) render(lastSnap, false); });
        bogieButtons[name] = button;
      }
      setAttr(nav, "class", names.length > 1 ? "bogies" : "bogies hidden");
      if (!names.includes(selectedBogie)) selectedBogie = names[0];
    }
    for (const name of names) setAttr(bogieButtons[name], "aria-pressed", String(name === selectedBogie));
    return bogies.find((b) => b.name === selectedBogie) || bogies[0];
  }

  // ---- main --------------------------------------------------------------------------
  let stressPlot, forcePlot;
  const legendItems = [];
  function renderLegend(channels) {
    const box = $("forces-legend");
    while (legendItems.length < channels.length) {
      const item = el("span", "", box);
      const swatch = el("i", "", item);
      const text = el("span", "", item);
      legendItems.push({ item, swatch, text });
    }
    legendItems.forEach((l, i) => {
      setAttr(l.item, "class", i < channels.length ? "" : "hidden");
      if (i >= channels.length) return;
      setText(l.text, channels[i].replace(/_/g, " "));
      const colour = FORCE_COLOURS[i % FORCE_COLOURS.length];
      if (l.swatch.style.background !== colour) l.swatch.style.background = colour;
    });
  }

  function setConnection(state, text) {
    const pill = $("connection");
    setAttr(pill, "class", "pill pill-" + state);
    setText(pill, text);
  }

  function render(snap, counted = true) {
    lastSnap = snap;
    const view = snap.bogies && snap.bogies.length ? selectBogie(snap.bogies) : snap;
    const f = view.fatigue;
    renderFatigue(f);
    if (view.motion) {
      setText($("speed"), sig(num(view.motion.speed_m_s) * 3.6, 3));
      setText($("distance"), sig(num(view.motion.distance_m) / 1000, 4));
    }
    const w = snap.window_s;
    const s = view.stress;
    setText($("stress-label"), s ? s.label + (s.measure ? " (" + s.measure.replace(/_/g, " ") + ")" : "") : "");
    stressPlot.update(w, s ? s.t_s : null, s ? [scaled(s.min_pa, 1e-6)] : [], s ? [scaled(s.max_pa, 1e-6)] : [],
      ["#ef5350"], "waiting for /bogie/stress_envelope and /bogie/fatigue_state");
    const fo = view.forces;
    if (fo) renderLegend(fo.channels);
    forcePlot.update(w, fo ? fo.t_s : null, fo ? fo.min_n.map((c) => scaled(c, 1e-3)) : [],
      fo ? fo.max_n.map((c) => scaled(c, 1e-3)) : [], FORCE_COLOURS, "waiting for /bogie/forces");
    renderHealth(snap.diagnostics, snap.topics);
    if (!f) setConnection("wait", "waiting for data");
    else if (f.age_s > STALE_AFTER_S) setConnection("stale", "no fatigue update for " + sig(f.age_s, 2) + " s");
    else setConnection("live", "live");
    if (!counted) return;  // a click on a bogie redraws the last snapshot: not a page update
    countRender();
    setText($("update-rate"), stats.ratePerS ? stats.ratePerS.toFixed(1) : "–");
  }

  function start() {
    stressPlot = new Plot($("stress-plot"), 1);
    forcePlot = new Plot($("forces-plot"), FORCE_COLOURS.length);
    buildHealth();
    const source = new EventSource("/events");
    source.onmessage = (event) => {
      stats.frames += 1;
      stats.lastFrameId = event.lastEventId;
      render(JSON.parse(event.data));
    };
    source.onerror = () => setConnection("down", "disconnected – retrying");
  }
  document.addEventListener("DOMContentLoaded", start);
})();
