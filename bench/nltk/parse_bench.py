"""NLTK's chart parsers on the same sentences with the same grammar as Duet's Earley parser.

The grammar is planner/lexicon/grammar.cfg with lexical rules generated from
planner/lexicon/lexicon.toml; sentences get the same preprocessing (lower case, homophones,
fillers, synonyms). Taught names (NAMESTR/TNAME/SNAME/LNAME) do not occur in the benchmark
sentences, which use storages through `REFWORDS STORAGE`.

NLTK's RecursiveDescentParser (the paper's) cannot run this grammar: it is left-recursive
(`LINKS -> LINKS RELP GROUP`), which sends recursive descent into an infinite loop.

Run: bench/nltk/setup.sh && bench/nltk/.venv/bin/python bench/nltk/parse_bench.py
"""
import pathlib
import statistics
import sys
import time
import tomllib

import nltk

ROOT = pathlib.Path(__file__).resolve().parents[2]
LEX = tomllib.loads((ROOT / "planner/lexicon/lexicon.toml").read_text())
GRAMMAR = (ROOT / "planner/lexicon/grammar.cfg").read_text()
SENTENCES = (ROOT / "planner/benches/sentences.txt").read_text().splitlines()


def lexical_rules():
    words = {}

    def add(terminal, w):
        words.setdefault(terminal, set()).add(w)

    for w, kind in LEX["verbs"].items():
        add({"pick": "VPICK", "place": "VPLACE"}.get(kind, "VACT"), w)
    for w in LEX["objects"]:
        add("OBJ", w)
    for w in LEX["adjectives"]["words"]:
        add("ADJ", w)
    for w in LEX["articles"]["words"]:
        add("DET", w)
    for w in LEX["time_units"]:
        add("UNIT", w)
    for w in list(LEX["numbers"]) + [str(n) for n in range(0, 61)]:
        add("NUM", w)
    for terminal, ws in LEX["keywords"].items():
        for w in ws:
            add(terminal, w)
    lines = []
    for t, ws in sorted(words.items()):
        lines.append(f"{t} -> " + " | ".join(f"'{w}'" for w in sorted(ws)))
    return "\n".join(lines)


def grammar():
    rules = []
    for line in GRAMMAR.splitlines():
        line = line.split("#")[0].strip()
        if line:
            rules.append(line)
    text = "\n".join(rules) + "\n" + lexical_rules()
    return nltk.CFG.fromstring(text)


def preprocess(sentence):
    ws = []
    for w in sentence.lower().split():
        w = "".join(c for c in w if c.isalnum())
        w = LEX["homophones"].get(w, w)
        if w and w not in LEX["fillers"]["words"]:
            ws.append(w)
    syn = sorted(((k.split(), v.split()) for k, v in LEX["synonyms"].items()), key=lambda kv: -len(kv[0]))
    out, i = [], 0
    while i < len(ws):
        for phrase, repl in syn:
            if ws[i : i + len(phrase)] == phrase:
                out.extend(repl)
                i += len(phrase)
                break
        else:
            out.append(ws[i])
            i += 1
    return out


def bench(parser, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        for s in SENTENCES:
            tree = next(parser.parse(preprocess(s)), None)
            assert tree is not None, s
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    g = grammar()
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    n = len(SENTENCES)
    print(f"nltk {nltk.__version__}, {n} sentences of 15-25 words, median of {runs} runs")
    for name, parser in [
        ("EarleyChartParser", nltk.parse.EarleyChartParser(g)),
        ("ChartParser (bottom-up left-corner)", nltk.ChartParser(g)),
    ]:
        t = bench(parser, runs)
        print(f"{name}: {t / n * 1e6:.0f} us/sentence = {n / t:.0f} sentences/s")


if __name__ == "__main__":
    main()
