// Building the page's elements: one element with its properties and children, and a table row
// of text cells (the sweep's classification, the special points, a calibration's tables).

export function element(tag, properties = {}, ...children) {
  const made = document.createElement(tag);
  Object.assign(made, properties);
  made.append(...children);
  return made;
}

// A row of cells `tag` ("td" or "th") holding the texts `cells`.
export function tableRow(cells, tag = "td", properties = {}) {
  return element("tr", properties, ...cells.map((text) => element(tag, { textContent: text })));
}
