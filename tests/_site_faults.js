// What a reader of one page of the site would see wrong, as a list of sentences (empty: none).
// Evaluated by tests/test_docs.py in headless Chromium after the page and MathJax are done.
(() => {
  const faults = [];
  const where = el => {
    const path = [];
    for (let e = el; e && e !== document.body && path.length < 3; e = e.parentElement)
      path.unshift(e.tagName.toLowerCase() + (e.id ? '#' + e.id : '') + (e.classList.length ? '.' + [...e.classList].join('.') : ''));
    return path.join(' > ');
  };
  const visible = el => el.checkVisibility({visibilityProperty: true});

  // raw TeX in the rendered text: a $, a \command or a \( \[ delimiter outside code and math
  const literal = 'pre, code, kbd, samp, script, style, textarea, .pre, .sig, .highlight, .math, mjx-container';
  const tex = /\$|\\[A-Za-z]{2,}|\\[()[\]{}]/;
  const text = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let n = text.nextNode(); n; n = text.nextNode()) {
    const el = n.parentElement;
    if (!el || el.closest(literal) || !visible(el)) continue;
    const m = n.textContent.match(tex);
    if (m) faults.push(`raw TeX ${JSON.stringify(m[0])} in "${n.textContent.trim().slice(0, 100)}" (${where(el)})`);
  }
  // math the page marks as math but MathJax did not typeset, or typeset as an error
  for (const el of document.querySelectorAll('.math'))
    if (visible(el) && !el.querySelector('mjx-container')) faults.push(`math not typeset: "${el.textContent.trim().slice(0, 80)}"`);
  for (const el of document.querySelectorAll('mjx-merror, [data-mjx-error]'))
    faults.push(`MathJax error: ${el.getAttribute('data-mjx-error') || el.textContent.slice(0, 80)}`);
  // images that did not load
  for (const img of document.images)
    if (!img.complete || img.naturalWidth === 0) faults.push(`missing image ${img.getAttribute('src')}`);

  // content wider than the window, or cut at the edge of a box that hides its overflow
  // (a box that scrolls is fine: its content can be reached)
  // (scrollbars shown as on a desktop: the page has the window less its vertical scrollbar)
  const page = document.documentElement;
  if (page.scrollWidth > page.clientWidth)
    faults.push(`page ${page.scrollWidth} px wide in a ${page.clientWidth} px window`);
  const rects = node => {
    if (node.nodeType !== Node.TEXT_NODE) return [node.getBoundingClientRect()];
    const range = document.createRange();
    range.selectNodeContents(node);
    return [...range.getClientRects()];
  };
  for (const el of document.body.querySelectorAll('*')) {
    if (el.clientWidth === 0 || el.scrollWidth <= el.clientWidth + 1 || !visible(el)) continue;
    const overflow = getComputedStyle(el).overflowX;
    if (overflow !== 'hidden' && overflow !== 'clip') continue;
    const left = el.getBoundingClientRect().left + el.clientLeft, right = left + el.clientWidth;
    const inside = document.createTreeWalker(el, NodeFilter.SHOW_ELEMENT | NodeFilter.SHOW_TEXT);
    for (let n = inside.nextNode(); n; n = inside.nextNode()) {
      const host = n.nodeType === Node.TEXT_NODE ? n.parentElement : n;
      if ((n.nodeType === Node.TEXT_NODE && !n.textContent.trim()) || !visible(host)) continue;
      const cut = rects(n).find(r => r.width > 0 && (r.right > right + 1 || r.left < left - 1));
      if (cut) {
        faults.push(`clipped: "${host.textContent.trim().slice(0, 40)}" (${where(host)}) spans ${Math.round(cut.left)}-${Math.round(cut.right)} px, `
                    + `${where(el)} shows ${Math.round(left)}-${Math.round(right)} px`);
        break;
      }
    }
  }
  // a table of the article wider than the article's column (even inside a scrolling box)
  const article = document.querySelector('.bd-article');
  for (const t of article ? article.querySelectorAll('table') : [])
    if (visible(t) && t.getBoundingClientRect().right > article.getBoundingClientRect().right + 1)
      faults.push(`table wider than the column: ${where(t)}`);
  // a heading of the article that runs past its column (under the page's table of contents)
  for (const h of article ? article.querySelectorAll('h1, h2, h3, h4') : []) {
    if (!visible(h)) continue;
    const range = document.createRange();
    range.selectNodeContents(h);
    if ([...range.getClientRects()].some(r => r.width > 0 && r.right > article.getBoundingClientRect().right + 1))
      faults.push(`heading past the column: "${h.textContent.trim().slice(0, 40)}"`);
  }
  // an entry of the page's table of contents cut at the window's edge
  for (const a of document.querySelectorAll('.bd-sidebar-secondary nav a')) {
    if (!visible(a)) continue;
    const range = document.createRange();
    range.selectNodeContents(a);
    if ([...range.getClientRects()].some(r => r.width > 0 && r.right > document.documentElement.clientWidth + 1))
      faults.push(`contents entry cut at the window's edge: "${a.textContent.trim().slice(0, 40)}"`);
  }
  // a table row with nothing in it (Sphinx's module index separates its letters with .pcap rows)
  for (const tr of document.querySelectorAll('tbody tr:not(.pcap)'))
    if ([...tr.cells].every(c => !c.textContent.trim() && !c.querySelector('img, svg'))) faults.push(`empty table row in ${where(tr)}`);

  // navigation: the site's contents in the left column, the top bar on one row
  const nav = document.querySelector('.bd-sidebar-primary');
  if (!nav || !visible(nav) || !nav.querySelector('nav a')) faults.push('no navigation in the left column');
  let rows = 0, bottom = -Infinity;
  for (const li of document.querySelectorAll('.bd-header .navbar-nav > li')) {
    if (!visible(li)) continue;
    const r = li.getBoundingClientRect();
    if (r.top >= bottom) { rows += 1; bottom = r.bottom; } else bottom = Math.max(bottom, r.bottom);
  }
  if (rows > 1) faults.push(`top navigation on ${rows} rows`);
  return faults;
})()
