// Charts that follow their container's width: a uPlot chart is drawn at a fixed pixel
// width, so without this a window made narrower (1400 → 800 px) leaves the charts at
// their old width and the page scrolls sideways. The container must be allowed to
// shrink (CSS min-width: 0 in a grid).

/** Resizes plot (a uPlot) to el's width whenever el's width changes, until plot leaves the page. */
export function followWidth(plot, el) {
  let width = el.clientWidth;
  const observer = new ResizeObserver(() => {
    if (!plot.root.isConnected) {  // destroyed or replaced
      observer.disconnect();
      return;
    }
    const w = el.clientWidth;
    if (w > 0 && w !== width) {
      width = w;
      plot.setSize({ width: w, height: plot.height });
    }
  });
  observer.observe(el);
  return plot;
}
