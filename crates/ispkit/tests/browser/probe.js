// The probe of tests/browser.rs, injected at the top of a copy of a report: records
// console errors and warnings, uncaught errors, failed loads and every
// request the page's Content-Security-Policy blocked, then measures each
// inline SVG figure once the page has loaded, and writes it all as JSON into
// a <pre> element with the id ispkit-probe, for `chromium --dump-dom`.
(function () {
  "use strict";
  var log = [];
  var note = function (kind, text) {
    log.push({ kind: kind, text: String(text) });
  };
  ["error", "warn"].forEach(function (level) {
    var original = console[level];
    console[level] = function () {
      note("console." + level, Array.prototype.join.call(arguments, " "));
      return original.apply(console, arguments);
    };
  });
  window.addEventListener("error", function (e) {
    var target = e.target && (e.target.src || e.target.href);
    note("error", e.message || target || "error event");
  }, true);
  window.addEventListener("unhandledrejection", function (e) {
    note("unhandledrejection", e.reason);
  });
  document.addEventListener("securitypolicyviolation", function (e) {
    note("request", e.blockedURI + " (" + e.violatedDirective + ")");
  });
  var drawn = function (svg, selector) {
    return Array.prototype.filter.call(svg.querySelectorAll(selector), function (el) {
      var b = el.getBBox();
      return b.width > 0 || b.height > 0;
    }).length;
  };
  // A box on the page: [left, top, width, height] in CSS pixels.
  var box = function (el) {
    var r = el.getBoundingClientRect();
    return [r.left, r.top, r.width, r.height];
  };
  window.addEventListener("load", function () {
    var figures = Array.prototype.map.call(document.querySelectorAll("svg"), function (svg) {
      var b = svg.getBBox();
      var r = svg.getBoundingClientRect();
      return {
        textBoxes: Array.prototype.map.call(svg.querySelectorAll("text"), box),
        circleBoxes: Array.prototype.map.call(svg.querySelectorAll("circle"), box),
        bbox: [b.x, b.y, b.width, b.height],
        rect: [r.width, r.height],
        polylines: drawn(svg, "polyline"),
        circles: drawn(svg, "circle"),
        lines: drawn(svg, "line"),
        texts: Array.prototype.map.call(svg.querySelectorAll("text"), function (t) {
          return t.textContent.trim();
        })
      };
    });
    var resources = performance.getEntriesByType("resource").map(function (e) {
      return e.name;
    });
    // The page's outline: each child of the body, as tag.class or h2:text.
    var outline = Array.prototype.map.call(document.body.children, function (el) {
      var tag = el.tagName.toLowerCase();
      if (tag === "h2") {
        return "h2:" + el.textContent.trim();
      }
      return el.className ? tag + "." + el.className : tag;
    });
    setTimeout(function () {
      var out = document.createElement("pre");
      out.id = "ispkit-probe";
      out.textContent = JSON.stringify({ log: log, resources: resources, figures: figures, outline: outline });
      document.body.appendChild(out);
    }, 0);
  });
})();
