'use strict';
// After a wrong token the server sends the browser back here with ?login=failed.
if (new URLSearchParams(location.search).get('login') === 'failed') {
  document.getElementById('failed').textContent = 'That token is not right.';
}
