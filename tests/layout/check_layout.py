#!/usr/bin/env python3
"""The layering rules of docs/architecture.md, checked on the source tree.

  framework/include/semesh/        the plugin contract: includes only itself
  framework/include/semesh/util/   helpers for plugins: the contract and itself
  framework/include/semesh/host/   the host: the framework only
  framework/                       includes nothing from another top-level folder
  libs/                            the framework and other libraries, never plugins or apps
  plugins/<stage>/<name>/          the contract and util (never the host), libraries; the
                                   folder's name is the plugin's name in YAML
  tests/                           reach a plugin's internals only through its *_testing.hpp
  docs/ (but docs/notebook/), READMEs and code comments say what is, not what was tried:
                                   no session numbers, dates or "not kept" trials

Usage: check_layout.py SOURCE_DIR. Prints every breach and exits 1 if there is one.
"""
import os
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
PLUGIN = re.compile(r'SEMESH_PLUGIN\(\s*\w+\s*,\s*"([^"]+)"\s*,\s*semesh::StageKind::(\w+)')
STAGE_FOLDER = {
    'DataSource': 'sources', 'Odometry': 'odometry', 'MaskSource': 'masks', 'ProjectionFilter': 'filters',
    'LabelTransfer': 'transfer', 'Integrator': 'integrators', 'Uncertainty': 'uncertainty', 'Mesher': 'meshers',
    'Exporter': 'exporters', 'Observer': 'observers',
}
SOURCE_ENDINGS = ('.cpp', '.hpp', '.h')
# Dated-trial prose belongs in docs/notebook/ (or the commit history), not in the docs a
# user reads or in the code.
HISTORY = re.compile(r'\bsession[- ]\d|\b20\d\d-\d\d-\d\d\b|\bnot kept\b|\btried and (dropped|not kept)\b', re.I)
COMMENT = re.compile(r'(//|^\s*#(?!\s*(include|define|if|endif|else|pragma|undef)))(.*)$')


def history_breaches(root):
    out = []
    docs = []
    for d, _, files in os.walk(root):
        rel_d = os.path.relpath(d, root)
        if rel_d.startswith(('.git', 'build', 'docs' + os.sep + 'notebook', 'tests')) or rel_d == 'docs/notebook':
            continue
        for f in files:
            if f.endswith('.md'):
                docs.append(os.path.join(d, f))
    for p in docs:
        with open(p, encoding='utf-8') as fh:
            for n, line in enumerate(fh, 1):
                if HISTORY.search(line):
                    out.append(f'{os.path.relpath(p, root)}:{n}: dated-trial prose belongs in docs/notebook/: {line.strip()[:80]}')
    for top in ('framework', 'libs', 'plugins', 'apps', 'bench', 'fuzz'):
        for d, _, files in os.walk(os.path.join(root, top)):
            for f in files:
                if not f.endswith(SOURCE_ENDINGS + ('.sh', '.py', '.txt')):
                    continue
                p = os.path.join(d, f)
                with open(p, encoding='utf-8') as fh:
                    for n, line in enumerate(fh, 1):
                        m = COMMENT.search(line)
                        if m and HISTORY.search(m.group(3)):
                            out.append(f'{os.path.relpath(p, root)}:{n}: a comment with dated-trial prose (say what and why; timings go to docs/)')
    return out


def sources(root, top):
    for d, _, files in os.walk(os.path.join(root, top)):
        for f in files:
            if f.endswith(SOURCE_ENDINGS):
                yield os.path.join(d, f)


def includes(path):
    with open(path, encoding='utf-8') as f:
        return INCLUDE.findall(f.read())


def main(root):
    breaches = []
    rel = lambda p: os.path.relpath(p, root)
    if os.path.exists(os.path.join(root, 'framework', 'cli')):
        breaches.append('framework/cli exists: the programs live in apps/')

    fw_inc = os.path.join(root, 'framework', 'include')
    fw_src = os.path.join(root, 'framework', 'src')
    for p in sources(root, 'framework'):
        here = os.path.dirname(p)
        for inc in includes(p):
            found = [c for c in (os.path.join(here, inc), os.path.join(fw_inc, inc), os.path.join(fw_src, inc)) if os.path.isfile(c)]
            if not found:
                breaches.append(f'{rel(p)}: includes "{inc}", which is not part of framework/')
                continue
            layer = os.path.relpath(found[0], fw_inc) if found[0].startswith(fw_inc) else None
            mine = os.path.relpath(p, fw_inc) if p.startswith(fw_inc) else None
            if mine and layer:
                contract = lambda q: q.count('/') == 1  # semesh/<name>.hpp
                if contract(mine) and not contract(layer):
                    breaches.append(f'{rel(p)}: the contract includes "{inc}" (contract headers include only the contract)')
                if mine.startswith('semesh/util/') and layer.startswith('semesh/host/'):
                    breaches.append(f'{rel(p)}: a util header includes the host ("{inc}")')

    for p in sources(root, 'libs'):
        for inc in includes(p):
            if inc.startswith('semesh/plugins/') or '/plugins/' in inc or inc.startswith('../'):
                breaches.append(f'{rel(p)}: a library includes "{inc}"')

    for p in sources(root, 'plugins'):
        for inc in includes(p):
            if inc.startswith('semesh/host/'):
                breaches.append(f'{rel(p)}: a plugin includes the host ("{inc}"); plugins use the contract and semesh/util')
            if inc.startswith('../'):
                breaches.append(f'{rel(p)}: includes "{inc}" by a relative path')
        with open(p, encoding='utf-8') as f:
            for name, kind in PLUGIN.findall(f.read()):
                want = os.path.join('plugins', STAGE_FOLDER[kind], name)
                if os.path.normpath(os.path.dirname(rel(p))) != want:
                    breaches.append(f'{rel(p)}: plugin "{name}" ({kind}) should live in {want}/')
                for needed in ('README.md', 'CMakeLists.txt'):
                    if not os.path.isfile(os.path.join(root, want, needed)):
                        breaches.append(f'{want}: no {needed}')

    for p in sources(root, 'tests'):
        for inc in includes(p):
            if inc.startswith('../') or 'plugins/' in inc:
                breaches.append(f'{rel(p)}: includes "{inc}"; tests reach plugin internals through the plugin\'s *_testing.hpp')

    for top in ('apps', 'libs', 'plugins', 'bench', 'fuzz', 'tests', 'examples'):
        for p in sources(root, top):
            for inc in includes(p):
                if '/' not in inc and inc.endswith('.hpp'):
                    name = inc
                    for lib in ('sim', 'eval', 'viewer'):
                        if os.path.isfile(os.path.join(root, 'libs', lib, 'include', 'semesh', lib, name)) and \
                                not os.path.isfile(os.path.join(os.path.dirname(p), name)):
                            breaches.append(f'{rel(p)}: includes the {lib} library\'s "{name}" by bare name (semesh/{lib}/{name})')

    breaches += history_breaches(root)

    for b in breaches:
        print('layout: ' + b)
    print(f'layout: {len(breaches)} breach(es)')
    return 1 if breaches else 0


if __name__ == '__main__':
    sys.exit(main(os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else '.')))
