// SVG charts for the experimenters' dashboard, drawn from numbers (no library): a bar chart with
// error bars and a line chart of several series. Both return an <svg> element; labels are set as
// text (never parsed as markup).
'use strict';

const SVG_NS = 'http://www.w3.org/2000/svg';
const CHART_COLOURS = ['#0072B2', '#E69F00', '#009E73', '#CC79A7', '#56B4E9', '#D55E00',
  '#F0E442', '#999999', '#332288', '#88CCEE', '#117733', '#AA4499'];

function svgEl(tag, attributes = {}, text) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  if (text !== undefined) node.textContent = text;
  return node;
}

// Ticks of 1, 2 or 5 times a power of ten, about five over [low, high].
function niceTicks(low, high) {
  const raw = (high - low) / 5;
  const power = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw);
  const ticks = [];
  for (let v = Math.ceil(low / step - 1e-9) * step; v <= high + 1e-9 * step; v += step) {
    ticks.push(Math.abs(v) < 1e-12 * step ? 0 : v);
  }
  return { step, ticks };
}

function valueRange(values, fixedMin, fixedMax) {
  let low = Math.min(0, ...values), high = Math.max(0, ...values);
  if (!(high > low)) high = low + 1;
  const { step } = niceTicks(low, high);
  return [fixedMin ?? Math.floor(low / step) * step, fixedMax ?? Math.ceil(high / step) * step];
}

function formatNumber(v) { return Number.isFinite(v) ? String(Number(v.toPrecision(3))) : 'n/a'; }

// bars: [{label, value, error}] (value null: no bar). Options: title, yLabel, min, max, width.
function barChart(bars, options = {}) {
  const width = options.width || 420, height = options.height || 260;
  const left = 56, right = 12, top = 28, bottom = 70;
  const finite = bars.filter((b) => Number.isFinite(b.value));
  const extents = finite.flatMap((b) => [b.value - (b.error || 0), b.value + (b.error || 0)]);
  const [low, high] = valueRange(extents, options.min, options.max);
  const plotH = height - top - bottom, plotW = width - left - right;
  const y = (v) => top + (high - v) / (high - low) * plotH;
  const slot = plotW / Math.max(bars.length, 1), barW = Math.min(48, slot * 0.7);
  const svg = svgEl('svg', { width, height, viewBox: `0 0 ${width} ${height}`, class: 'chart',
    role: 'img', 'aria-label': options.title || 'bar chart' });
  if (options.title) svg.append(svgEl('text', { x: width / 2, y: 17, 'text-anchor': 'middle', class: 'chart-title' }, options.title));
  for (const t of niceTicks(low, high).ticks) {
    svg.append(svgEl('line', { x1: left, x2: width - right, y1: y(t), y2: y(t), stroke: '#e4e4e4' }),
      svgEl('text', { x: left - 5, y: y(t) + 4, 'text-anchor': 'end', class: 'chart-tick' }, formatNumber(t)));
  }
  if (options.yLabel) {
    svg.append(svgEl('text', { transform: `translate(13,${top + plotH / 2}) rotate(-90)`,
      'text-anchor': 'middle', class: 'chart-tick' }, options.yLabel));
  }
  const zero = y(Math.min(Math.max(0, low), high));
  bars.forEach((b, i) => {
    const cx = left + slot * (i + 0.5);
    if (Number.isFinite(b.value)) {
      const top1 = Math.min(zero, y(b.value)), bottom1 = Math.max(zero, y(b.value));
      const rect = svgEl('rect', { x: cx - barW / 2, y: top1, width: barW, height: Math.max(bottom1 - top1, 0.5),
        fill: b.colour || CHART_COLOURS[i % CHART_COLOURS.length], class: 'bar' });
      rect.append(svgEl('title', {}, `${b.label}: ${formatNumber(b.value)}` +
        (b.error ? ` ± ${formatNumber(b.error)}` : '') + (b.n !== undefined ? ` (n = ${b.n})` : '')));
      svg.append(rect);
      if (b.error > 0) {
        const e1 = y(b.value + b.error), e2 = y(b.value - b.error);
        svg.append(svgEl('path', { d: `M${cx} ${e1}V${e2}M${cx - 6} ${e1}H${cx + 6}M${cx - 6} ${e2}H${cx + 6}`,
          stroke: '#222', 'stroke-width': 1.5, fill: 'none', class: 'error-bar' }));
      }
    } else {
      svg.append(svgEl('text', { x: cx, y: zero - 4, 'text-anchor': 'middle', class: 'chart-tick' }, 'n/a'));
    }
    // Under the bar when it fits its slot (about 6 px a character), on two lines at ' - ' if
    // need be (the dash kept at the end of the first), else turned.
    const parts = b.label.split(' - ');
    const lines = b.label.length * 6 < slot ? [b.label]
      : parts.map((part, k) => (k < parts.length - 1 ? part + ' -' : part));
    if (lines.every((line) => line.length * 6 < slot)) {
      lines.forEach((line, k) => svg.append(svgEl('text', { x: cx, y: top + plotH + 15 + 13 * k,
        'text-anchor': 'middle', class: 'chart-tick' }, line)));
    } else {
      svg.append(svgEl('text', { transform: `translate(${cx + 3},${top + plotH + 10}) rotate(-35)`,
        'text-anchor': 'end', class: 'chart-tick' }, b.label));
    }
  });
  svg.append(svgEl('line', { x1: left, x2: width - right, y1: zero, y2: zero, stroke: '#333' }),
    svgEl('line', { x1: left, x2: left, y1: top, y2: top + plotH, stroke: '#333' }));
  return svg;
}

// series: [{name, values: [number per x]}], xs: the x values. Options: title, xLabel, min, max.
function lineChart(series, xs, options = {}) {
  const width = options.width || 420, height = options.height || 260;
  const left = 56, right = 120, top = 28, bottom = 40;
  const [low, high] = valueRange(series.flatMap((s) => s.values.filter(Number.isFinite)), options.min, options.max);
  const plotH = height - top - bottom, plotW = width - left - right;
  const x0 = Math.min(...xs), x1 = Math.max(...xs);
  const x = (v) => left + (x1 > x0 ? (v - x0) / (x1 - x0) : 0.5) * plotW;
  const y = (v) => top + (high - v) / (high - low) * plotH;
  const svg = svgEl('svg', { width, height, viewBox: `0 0 ${width} ${height}`, class: 'chart',
    role: 'img', 'aria-label': options.title || 'line chart' });
  if (options.title) svg.append(svgEl('text', { x: (left + width - right) / 2, y: 17, 'text-anchor': 'middle', class: 'chart-title' }, options.title));
  for (const t of niceTicks(low, high).ticks) {
    svg.append(svgEl('line', { x1: left, x2: width - right, y1: y(t), y2: y(t), stroke: '#e4e4e4' }),
      svgEl('text', { x: left - 5, y: y(t) + 4, 'text-anchor': 'end', class: 'chart-tick' }, formatNumber(t)));
  }
  for (const v of xs) {
    svg.append(svgEl('text', { x: x(v), y: top + plotH + 15, 'text-anchor': 'middle', class: 'chart-tick' }, String(v)));
  }
  if (options.xLabel) {
    svg.append(svgEl('text', { x: (left + width - right) / 2, y: height - 6, 'text-anchor': 'middle', class: 'chart-tick' }, options.xLabel));
  }
  series.forEach((s, i) => {
    const colour = CHART_COLOURS[i % CHART_COLOURS.length];
    const points = s.values.map((v, k) => `${x(xs[k])},${y(v)}`).join(' ');
    svg.append(svgEl('polyline', { points, fill: 'none', stroke: colour, 'stroke-width': 2, class: 'series' }));
    svg.append(svgEl('text', { x: width - right + 6, y: top + 12 + i * 14, fill: colour, class: 'chart-tick' }, s.name));
  });
  svg.append(svgEl('line', { x1: left, x2: left, y1: top, y2: top + plotH, stroke: '#333' }),
    svgEl('line', { x1: left, x2: width - right, y1: y(Math.min(Math.max(0, low), high)), y2: y(Math.min(Math.max(0, low), high)), stroke: '#333' }));
  return svg;
}
