// What happens on the participant's page besides the answers (docs/api.md, "Client events"):
// events are queued and sent in batches to POST /api/participants/{token}/events, before each
// answer and with navigator.sendBeacon when the page is hidden or left. Each event carries the
// tab's random id and a sequence number that survives reloads, so a batch sent twice is stored
// once.
'use strict';

const ClientEvents = (() => {
  const MAX_BATCH = 50;  // the server's limit per request
  let path = null;
  let step = null;
  const queue = [];

  const stored = (key, make) => {
    try {
      let value = sessionStorage.getItem(key);
      if (value === null) { value = make(); sessionStorage.setItem(key, value); }
      return value;
    } catch (error) {
      return make();  // storage refused (a privacy mode): this page's own value
    }
  };
  const tab = stored('scalestudy:tab', () => {
    const bytes = new Uint8Array(12);
    crypto.getRandomValues(bytes);
    return Array.from(bytes, (b) => b.toString(16).padStart(2, '0')).join('');
  });
  let seq = Number(stored('scalestudy:event-seq', () => '0'));

  // Starts sending for the participant of `token`.
  function start(token) { path = '/api/participants/' + encodeURIComponent(token) + '/events'; }
  // The step the next events happen on (its public id).
  function onStep(id) { step = id; }

  function record(type, detail = {}) {
    seq += 1;
    try { sessionStorage.setItem('scalestudy:event-seq', String(seq)); } catch (error) { /* as above */ }
    queue.push({ type, step, at: Math.round(performance.timeOrigin + performance.now()), seq, detail });
    if (queue.length >= MAX_BATCH) flush();
  }

  // Sends what is queued; `leaving`: the page is being hidden or unloaded (a beacon outlives it).
  function flush(leaving = false) {
    while (path && queue.length > 0) {
      const events = queue.splice(0, MAX_BATCH);
      const body = JSON.stringify({ tab, events });
      if (leaving && navigator.sendBeacon &&
          navigator.sendBeacon(path, new Blob([body], { type: 'application/json' }))) continue;
      fetch(path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body, keepalive: true })
        .then((reply) => { if (reply.status >= 500) queue.unshift(...events); })
        .catch(() => { queue.unshift(...events); });  // offline: with the next batch
    }
  }

  document.addEventListener('visibilitychange', () => {
    record('visibility', { state: document.visibilityState });
    if (document.visibilityState === 'hidden') flush(true);
  });
  window.addEventListener('pagehide', () => flush(true));
  window.addEventListener('blur', () => record('blur'));
  window.addEventListener('focus', () => record('focus'));

  return { start, onStep, record, flush };
})();
