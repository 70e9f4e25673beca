// sinscal report: draws the figures of the page's data (script#report-data) with Chart.js, then
// records on <body> what a test (tests/report) or a reader can check: data-figures (figures on the
// page), data-drawn (figures whose canvas holds plotted colour), data-errors (script errors),
// data-csp-violations (loads the page's Content-Security-Policy refused), data-resources (loads made).
(function () {
  "use strict";
  var status = { errors: 0, violations: 0 };
  window.addEventListener("error", function () { status.errors += 1; });
  document.addEventListener("securitypolicyviolation", function () { status.violations += 1; });

  // Saturated colours (distinguishable in grey print by the dashes of the bands).
  var palette = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"];
  var charts = [];
  var data = JSON.parse(document.getElementById("report-data").textContent);

  function axis(log, label, categories, integer) {
    var a = { type: log ? "logarithmic" : "linear", title: { display: label !== "", text: label },
              ticks: { font: { size: 10 } }, grid: { color: "#e3e3e3" } };
    if (integer) { a.ticks.stepSize = 1; a.ticks.precision = 0; a.offset = true; }
    if (categories) {
      a.min = -0.5;
      a.max = categories.length - 0.5;
      a.afterBuildTicks = function (scale) {
        scale.ticks = categories.map(function (name, index) { return { value: index }; });
      };
      a.ticks.callback = function (value) { return categories[value] !== undefined ? categories[value] : ""; };
      a.grid.display = false;
    }
    return a;
  }

  function dataset(series, index, pairedColour) {
    var colour = palette[pairedColour % palette.length];
    var points = [];
    for (var i = 0; i < series.x.length; i += 1) points.push({ x: series.x[i], y: series.y[i] });
    var d = { label: series.label, data: points, borderColor: colour, backgroundColor: colour,
              borderWidth: 1.6, pointRadius: 0, showLine: true, fill: false, parsing: false };
    if (series.kind === "points") { d.showLine = false; d.pointRadius = 4; }
    if (series.kind === "step") { d.stepped = "before"; d.borderWidth = 2; }
    if (series.dashed) { d.borderDash = [6, 4]; d.borderWidth = 1.2; }
    return d;
  }

  function draw(figure) {
    var canvas = document.getElementById(figure.id);
    var datasets = [];
    var colour = 0;
    for (var i = 0; i < figure.series.length; i += 1) {
      var s = figure.series[i];
      // An unlabelled series continues the previous one's look (the upper edge of a band).
      if (s.label !== "" && i > 0) colour += 1;
      datasets.push(dataset(s, i, colour));
    }
    var chart = new Chart(canvas.getContext("2d"), {
      type: "scatter",
      data: { datasets: datasets },
      options: {
        animation: false, responsive: true, maintainAspectRatio: false, devicePixelRatio: 2,
        plugins: {
          title: { display: true, text: figure.title, font: { size: 12 } },
          legend: { labels: { boxWidth: 14, font: { size: 10 }, filter: function (item) { return item.text !== ""; } } },
          tooltip: { enabled: true }
        },
        scales: { x: axis(figure.x_log, figure.x_label, null, figure.x_integer),
                  y: axis(figure.y_log, figure.y_label, figure.y_categories || null) }
      }
    });
    charts.push(chart);
  }

  // Pixels of plotted colour (saturated: axes, grid and text are grey) inside a chart's plot area
  // (the legend's colour boxes and the title are outside it).
  function ink(chart) {
    var area = chart.chartArea;
    var ratio = chart.currentDevicePixelRatio;
    var x = Math.floor(area.left * ratio), y = Math.floor(area.top * ratio);
    var w = Math.max(1, Math.floor((area.right - area.left) * ratio)), h = Math.max(1, Math.floor((area.bottom - area.top) * ratio));
    var pixels = chart.ctx.getImageData(x, y, w, h).data;
    var count = 0;
    for (var i = 0; i < pixels.length; i += 4) {
      var r = pixels[i], g = pixels[i + 1], b = pixels[i + 2], a = pixels[i + 3];
      if (a > 128 && Math.max(r, g, b) - Math.min(r, g, b) > 60) count += 1;
    }
    return count;
  }

  for (var k = 0; k < data.figures.length; k += 1) {
    try { draw(data.figures[k]); } catch (e) { status.errors += 1; if (window.console) console.error(e); }
  }
  window.addEventListener("beforeprint", function () { charts.forEach(function (c) { c.resize(); }); });
  window.addEventListener("afterprint", function () { charts.forEach(function (c) { c.resize(); }); });

  window.setTimeout(function () {
    var drawn = 0;
    for (var k = 0; k < charts.length; k += 1) {
      var n = ink(charts[k]);
      charts[k].canvas.setAttribute("data-ink", String(n));
      if (n > 0) drawn += 1;
    }
    var body = document.body;
    body.setAttribute("data-figures", String(data.figures.length));
    body.setAttribute("data-drawn", String(drawn));
    body.setAttribute("data-errors", String(status.errors));
    body.setAttribute("data-csp-violations", String(status.violations));
    body.setAttribute("data-resources", String(performance.getEntriesByType("resource").length));
    body.setAttribute("data-report-status", "done");
  }, 0);
})();
