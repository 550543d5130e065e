"use strict";
(function () {
  var text = new Intl.Collator(undefined, { numeric: true });
  function key(td, type) {
    if (td.hasAttribute("data-null")) return null;
    if (type === "text") return td.textContent;
    var v = Number(td.getAttribute("data-v"));
    return isNaN(v) ? null : v;
  }
  function sort(table, col, th) {
    var type = th.getAttribute("data-type");
    var dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
    var body = table.tBodies[0];
    var rows = Array.prototype.map.call(body.rows, function (tr) {
      return { tr: tr, k: key(tr.cells[col], type), i: +tr.getAttribute("data-i") };
    });
    rows.sort(function (a, b) {
      if (a.k === null || b.k === null) {
        return a.k === b.k ? a.i - b.i : a.k === null ? 1 : -1; // missing last
      }
      var c = type === "text" ? text.compare(a.k, b.k) : a.k < b.k ? -1 : a.k > b.k ? 1 : 0;
      return dir * c || a.i - b.i;
    });
    rows.forEach(function (r) { body.appendChild(r.tr); });
    Array.prototype.forEach.call(th.parentNode.cells, function (h) { h.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", dir > 0 ? "ascending" : "descending");
  }
  Array.prototype.forEach.call(document.querySelectorAll("table.sortable"), function (table) {
    Array.prototype.forEach.call(table.tBodies[0].rows, function (tr, i) { tr.setAttribute("data-i", i); });
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (th, col) {
      th.addEventListener("click", function () { sort(table, col, th); });
      th.addEventListener("keydown", function (e) {
        if (e.key === "Enter" || e.key === " ") { e.preventDefault(); sort(table, col, th); }
      });
    });
  });
})();
