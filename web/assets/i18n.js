// The participant pages' words, in the study's language: web/i18n/<language>.json (the protocol's
// "language"; docs/operations.md section 2). Every text the pages show that the protocol does not
// supply goes through t(key, values); load() also sets <html lang> and dir, and the texts of the
// static HTML marked data-i18n.
'use strict';

const I18n = (() => {
  // The languages of web/i18n/ (a test keeps this list equal to the folder's files).
  const LANGUAGES = ['ar', 'de', 'en', 'es', 'zh-Hans'];
  let messages = {};
  let loaded = 'en';

  // The browser's preferred language that has a catalog, for pages shown before a study is known
  // (an unknown link); else English.
  function browserLanguage(known = LANGUAGES) {
    for (const wanted of navigator.languages || [navigator.language || 'en']) {
      const match = known.find((k) => k.toLowerCase() === wanted.toLowerCase() ||
        k.toLowerCase() === wanted.toLowerCase().split('-')[0] ||
        (k === 'zh-Hans' && /^zh(-cn|-sg|-hans)?$/i.test(wanted)));
      if (match) return match;
    }
    return 'en';
  }

  // Fetches the catalog (retried like the API while the server is unreachable) and applies it.
  async function load(language, dir) {
    const path = '/i18n/' + encodeURIComponent(language || 'en') + '.json';
    for (let attempt = 0; ; ++attempt) {
      try {
        const response = await fetch(path);
        if (response.ok) {
          messages = await response.json();
          loaded = language;
          break;
        }
        if (response.status === 404 && language !== 'en') return load('en', 'ltr');
      } catch (error) {
        // offline: retry below
      }
      await new Promise((resolve) => setTimeout(resolve, Math.min(8000, 250 * 2 ** attempt)));
    }
    document.documentElement.lang = loaded;
    document.documentElement.dir = dir || messages._dir || 'ltr';
    for (const node of document.querySelectorAll('[data-i18n]')) node.textContent = t(node.dataset.i18n);
    if (!document.title || document.title === 'Study') document.title = t('page.title');
  }

  // The text of `key` with each {name} replaced by values[name].
  function t(key, values = {}) {
    const text = typeof messages[key] === 'string' ? messages[key] : key;
    return text.replace(/\{(\w+)\}/g, (whole, name) => (name in values ? String(values[name]) : whole));
  }

  // A number as the language writes it (0.3, 0,3, ٠٫٣), at most two decimals.
  function number(value) {
    return new Intl.NumberFormat(loaded, { maximumFractionDigits: 2, minimumFractionDigits: 1 }).format(value);
  }

  return {
    load, t, number, browserLanguage,
    get language() { return loaded; },
    get rtl() { return document.documentElement.dir === 'rtl'; },
  };
})();
