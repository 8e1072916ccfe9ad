// The JSON API (docs/api.md) as the pages use it: requests are retried with backoff on network
// failures, 5xx and any reply that is not the API's JSON (a reverse proxy's own HTML error page,
// an empty body), always with the identical body (the server is idempotent), and a banner shows
// until the server itself answers.
'use strict';

const Api = (() => {
  const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

  function setOffline(offline) {
    const banner = document.getElementById('offline');
    if (banner) banner.hidden = !offline;
  }

  // The reply's body when it is the API's (every API reply is a JSON object), else null.
  async function apiBody(response) {
    try {
      const body = JSON.parse(await response.text());
      return body !== null && typeof body === 'object' && !Array.isArray(body) ? body : null;
    } catch (error) {
      return null;  // HTML, plain text, empty, or cut off
    }
  }

  // Resolves to {status, body, retryAfter} (body: a JSON object; retryAfter: the Retry-After
  // header in seconds, or null) once the server answers with a status below 500; retries until
  // then.
  async function request(method, path, body) {
    const init = { method, headers: {}, cache: 'no-store' };
    if (body !== undefined) {
      init.headers['Content-Type'] = 'application/json';
      init.body = JSON.stringify(body);  // built once: every retry sends the same bytes
    }
    for (let attempt = 0; ; ++attempt) {
      try {
        const response = await fetch(path, init);
        const reply = response.status < 500 ? await apiBody(response) : null;
        if (reply) {
          setOffline(false);
          const retryAfter = Number.parseInt(response.headers.get('Retry-After') || '', 10);
          return { status: response.status, body: reply,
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
