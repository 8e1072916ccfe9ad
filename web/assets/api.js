// The JSON API (docs/api.md) as the pages use it: requests are retried with backoff on network
// failures and 5xx with the identical body (the server is idempotent), and a banner shows while
// the server is unreachable.
'use strict';

const Api = (() => {
  const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

  function setOffline(offline) {
    const banner = document.getElementById('offline');
    if (banner) banner.hidden = !offline;
  }

  // Resolves to {status, body, retryAfter} (retryAfter: the Retry-After header in seconds, or
  // null); retries until the server answers with a status below 500.
  async function request(method, path, body) {
    const init = { method, headers: {}, cache: 'no-store' };
    if (body !== undefined) {
      init.headers['Content-Type'] = 'application/json';
      init.body = JSON.stringify(body);  // built once: every retry sends the same bytes
    }
    for (let attempt = 0; ; ++attempt) {
      try {
        const response = await fetch(path, init);
        if (response.status < 500) {
          setOffline(false);
          const text = await response.text();
          const retryAfter = Number.parseInt(response.headers.get('Retry-After') || '', 10);
          return { status: response.status, body: text ? JSON.parse(text) : null,
            retryAfter: Number.isFinite(retryAfter) ? retryAfter : null };
        }
      } catch (error) {
        // network failure: retry below
      }
      setOffline(true);
      await sleep(Math.min(8000, 250 * 2 ** attempt));
    }
  }

  return { request };
})();
