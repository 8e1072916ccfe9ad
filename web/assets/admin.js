// The experimenters' page (/admin, behind the admin cookie): the study's counts, open/close, and
// the data downloads. The dashboard with participants and plots is still to come.
'use strict';

const app = document.getElementById('app');
const TABLES = ['answers', 'participants', 'participants_wide', 'ratings', 'surveys',
  'quiz_attempts', 'client_events'];

function el(tag, attributes = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) {
    if (key === 'text') node.textContent = value;
    else if (key.startsWith('on')) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value);
  }
  node.append(...children);
  return node;
}

async function load() {
  const response = await fetch('/api/admin/studies', { cache: 'no-store' });
  if (response.status === 401) { location.assign('/admin'); return; }
  const [study] = await response.json();
  show(study);
}

function show(study) {
  const base = '/api/admin/studies/' + encodeURIComponent(study.id);
  const toggle = el('button', { class: 'primary', text: study.open ? 'Close the study' : 'Open the study',
    onclick: async () => {
      toggle.disabled = true;
      const r = await fetch(base + (study.open ? '/close' : '/open'), { method: 'POST' });
      show(await r.json());
    } });
  const downloads = el('ul', {}, el('li', {}, el('a', { href: base + '/export.json', text: 'Everything (JSON)' })),
    ...TABLES.map((t) => el('li', {}, el('a', { href: base + '/export/' + t + '.csv', text: t + '.csv' }),
      ' (', el('a', { href: base + '/export/' + t + '.csv?bom=1', text: 'for Excel' }), ')')));
  const logout = el('form', { method: 'post', action: '/admin/logout' },
    el('button', { type: 'submit', text: 'Log out' }));
  app.replaceChildren(el('h1', { text: study.title }),
    el('p', { id: 'counts', text: study.participants + ' participants, ' + study.completed + ' completed, ' +
      study.answers + ' answers. The study is ' + (study.open ? 'open' : 'closed') + '.' }),
    el('div', { class: 'actions' }, toggle), el('h2', { text: 'Data' }), downloads, logout);
}

load();
setInterval(load, 10000);
