'use strict';
// After a wrong email, password or token the server sends the browser back here with
// ?login=failed (never saying which part was wrong).
if (new URLSearchParams(location.search).get('login') === 'failed') {
  document.getElementById('failed').textContent =
    'That did not work: check the email and password (or the admin token).';
}
