// The page's CSS: view.html has none of its own, so the script injects it.

const kCss = `
html, body { margin: 0; height: 100%; overflow: hidden; background: #f4f4f4; }
body { font: 13px/1.35 system-ui, -apple-system, "Segoe UI", Roboto, Helvetica, Arial, sans-serif; color: #222; }
#confmap-status { display: none; }
#confmap-canvas { position: fixed; left: 0; top: 0; display: block; outline: none; touch-action: none; }
#confmap-panel { position: fixed; left: 0; top: 0; bottom: 0; width: 330px; box-sizing: border-box;
  overflow-y: auto; background: rgba(255,255,255,0.94); border-right: 1px solid #d8d8d8;
  box-shadow: 2px 0 6px rgba(0,0,0,0.06); z-index: 2; }
#confmap-panel.cm-collapsed { width: auto; bottom: auto; overflow: hidden; border-bottom: 1px solid #d8d8d8; }
#confmap-panel.cm-collapsed .cm-body { display: none; }
.cm-head { display: flex; align-items: center; gap: 8px; padding: 10px 12px; border-bottom: 1px solid #e4e4e4; }
.cm-head h1 { font-size: 15px; margin: 0; flex: 1; overflow: hidden; text-overflow: ellipsis; white-space: nowrap; }
.cm-head h1 small { display: block; font-size: 11px; font-weight: normal; color: #777; }
.cm-head button, .cm-button { border: 1px solid #ccc; background: #fafafa; border-radius: 4px; cursor: pointer; padding: 2px 8px; }
.cm-body { padding: 4px 12px 12px; }
.cm-section { margin-top: 10px; }
.cm-section h2 { font-size: 11px; text-transform: uppercase; letter-spacing: 0.06em; color: #666; margin: 0 0 5px; }
.cm-row { display: flex; align-items: center; gap: 8px; }
.cm-row input[type=range] { flex: 1; }
.cm-row output { width: 3em; text-align: right; font-variant-numeric: tabular-nums; }
.cm-layers { display: grid; grid-template-columns: 1fr 1fr; gap: 2px 8px; }
.cm-layers label { display: inline-flex; align-items: center; white-space: nowrap; }
.cm-layers label.cm-absent { color: #aaa; }
.cm-bar { height: 12px; border-radius: 2px; border: 1px solid #bbb; }
.cm-bar-labels { display: flex; justify-content: space-between; font-size: 11px; color: #555; }
table.cm-table { border-collapse: collapse; width: 100%; font-variant-numeric: tabular-nums; }
table.cm-table td { padding: 1px 0; vertical-align: top; }
table.cm-table td:first-child { white-space: nowrap; }
table.cm-table td:last-child { text-align: right; padding-left: 8px; }
.cm-note { color: #666; font-size: 12px; }
.cm-errors { margin-top: 10px; padding: 6px 8px; background: #fdecea; border: 1px solid #f1b0a8; color: #8a1f11;
  border-radius: 4px; font-size: 12px; white-space: pre-wrap; }
.cm-plot { display: block; font-size: 10px; fill: #444; }
.cm-axis { stroke: #888; stroke-width: 1; }
.cm-curve { stroke: #1f4fbf; stroke-width: 2; }
.cm-optimal { stroke: #2a9d3a; stroke-width: 1.5; stroke-dasharray: 5 3; }
.cm-random { stroke: #999; stroke-width: 1.5; stroke-dasharray: 2 3; }
.cm-bar-all { fill: none; stroke: #bbb; stroke-width: 1; }
.cm-threshold { stroke: #222; stroke-width: 1; stroke-dasharray: 3 2; }
`;

export function injectStyle(doc) {
  const style = doc.createElement("style");
  style.textContent = kCss;
  doc.head.appendChild(style);
}
