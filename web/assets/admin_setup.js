'use strict';
// The one-time setup link is /admin/setup#<token>: the token is in the fragment, which the
// browser never sends to the server or a proxy's log; the form posts it in its body.
const token = location.hash.slice(1);
document.getElementById('setup-token').value = token;
const error = new URLSearchParams(location.search).get('error');
const failed = document.getElementById('failed');
if (error === 'link') failed.textContent = 'This setup link was used, has expired or is unknown: ask for a new one.';
else if (error === 'password') failed.textContent = 'The password needs 10 to 1024 characters. Open your setup link again.';
else if (!token) failed.textContent = 'Open the setup link you were given (it ends with #...).';
