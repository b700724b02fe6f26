#!/usr/bin/env python3
"""Checks every relative link (and #anchor) in the given Markdown files.

Usage: scripts/check-links.py README.md CHANGELOG.md docs/*.md
"""
import os, re, sys, unicodedata
def slug(h):
    h = re.sub(r'`', '', h).strip().lower()
    out = []
    for ch in h:
        cat = unicodedata.category(ch)
        if ch in ' -' or cat[0] in 'LMN' or cat == 'Pc':
            out.append('-' if ch == ' ' else ch)
    return ''.join(out)
def anchors(path):
    seen = {}; res = set(); fence = False
    for line in open(path, encoding='utf-8'):
        if line.startswith('```'): fence = not fence; continue
        if fence: continue
        m = re.match(r'(#{1,6})\s+(.*?)\s*#*\s*$', line)
        if m:
            s = slug(re.sub(r'\[([^\]]*)\]\([^)]*\)', r'\1', m.group(2)))
            n = seen.get(s, 0); seen[s] = n + 1
            res.add(s if n == 0 else f'{s}-{n}')
    return res
bad = 0; count = 0
for md in sys.argv[1:]:
    text = open(md, encoding='utf-8').read()
    text = re.sub(r'```.*?```', '', text, flags=re.S)
    for m in re.finditer(r'!?\[[^\]]*\]\(([^)\s]+)\)', text):
        url = m.group(1)
        if re.match(r'[a-z]+:', url): continue
        count += 1
        target, _, frag = url.partition('#')
        tpath = os.path.normpath(os.path.join(os.path.dirname(md), target)) if target else md
        if not os.path.exists(tpath):
            print(f'{md}: missing file {url}'); bad += 1; continue
        if frag and tpath.endswith('.md') and frag not in anchors(tpath):
            print(f'{md}: missing anchor {url}'); bad += 1
print(f'{count} relative links checked, {bad} broken')
sys.exit(1 if bad else 0)
