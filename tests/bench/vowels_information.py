#!/usr/bin/env python3
# How much of the speakers' identity kerr/vowels' fluents still hold, measured
# without verbd's classifiers: the account of why the signature and the k-NN
# stay far below 90 % there (docs/results.md, "Why vowels stays low").
#  1. Normalisation: the share of (episode, coefficient) pairs whose level
#     fluents reach both the lowest and the highest level (1 and 5): a scale
#     fitted per episode keeps each coefficient's shape, not its value.
#  2. The most the levels can say: each episode as its 11 level curves over
#     time, resampled to 20 points (everything the level fluents hold but
#     the up/down slope fluents, which follow from them), classified by
#     1-NN and 10-NN (Euclidean, majority) in 10 stratified folds.
#  3. Order left out: each episode as the time each proposition holds
#     (level and slope fluents), 1-NN and 10-NN by cosine.
#  Both also by the nearest class mean (one profile per class, as a
#  signature is one sequence per class).
# Not a CI test; a figure for docs. Pure Python (no numpy): about a minute.
# Usage: python3 tests/bench/vowels_information.py [../shared/data/kerr/vowels] [SEED=1]
import glob, math, os, random, re, sys

folder = sys.argv[1] if len(sys.argv) > 1 else "../shared/data/kerr/vowels"
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
fluent = re.compile(r'\("\((lpc-\d+) (\w+)\)" (\d+) (\d+)\)')
episodes = []  # (label, {(coef, value): [(start, end)]}, length)
for path in sorted(glob.glob(os.path.join(folder, "*.lisp"))):
    label = os.path.basename(path)[:-5]
    for chunk in re.split(r"\n\(\d+\n", "\n" + open(path).read())[1:]:
        props, length = {}, 0
        for m in fluent.finditer(chunk):
            key = (m.group(1), m.group(2))
            s, e = int(m.group(3)), int(m.group(4))
            props.setdefault(key, []).append((s, e))
            length = max(length, e)
        episodes.append((label, props, length))
if not episodes:
    sys.exit("no episodes under " + folder)
coefs = sorted({c for _, p, _ in episodes for c, _ in p}, key=lambda c: int(c.split("-")[1]))

pairs = spanning = 0
for _, props, _ in episodes:
    for c in coefs:
        levels = {int(v) for (cc, v) in props if cc == c and v.isdigit()}
        if levels:
            pairs += 1
            spanning += 1 in levels and 5 in levels
print(f"{len(episodes)} episodes, {len(coefs)} coefficients, mean length "
      f"{sum(l for *_, l in episodes) / len(episodes):.1f} steps")
print(f"normalisation: {spanning} of {pairs} (episode, coefficient) pairs reach both level 1 and "
      f"level 5 ({100 * spanning / pairs:.1f} %)")

POINTS = 20
def curves(props, length):
    out = []
    for c in coefs:
        at = [0.0] * length
        for (cc, v), spans in props.items():
            if cc == c and v.isdigit():
                for s, e in spans:
                    for t in range(s, min(e, length)):
                        at[t] = float(v)
        out += [at[min(length - 1, int(i * length / POINTS))] for i in range(POINTS)]
    return out

def durations(props):
    return {k: sum(e - s for s, e in spans) for k, spans in props.items()}

curve = [curves(p, l) for _, p, l in episodes]
bag = [durations(p) for _, p, _ in episodes]
labels = [l for l, _, _ in episodes]

def euclid(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))

def cosine_distance(a, b):
    dot = sum(v * b.get(k, 0) for k, v in a.items())
    na = math.sqrt(sum(v * v for v in a.values()))
    nb = math.sqrt(sum(v * v for v in b.values()))
    return 1 - dot / (na * nb) if na and nb else 1.0

# Stratified folds: each class shuffled with the seed, dealt round-robin.
rng = random.Random(seed)
fold, deal = [0] * len(labels), 0
for cls in sorted(set(labels)):
    members = [i for i, l in enumerate(labels) if l == cls]
    rng.shuffle(members)
    for i in members:
        fold[i] = deal % 10
        deal += 1

def accuracy(distance, items, k):
    per_fold = []
    for f in range(10):
        test = [i for i in range(len(items)) if fold[i] == f]
        train = [i for i in range(len(items)) if fold[i] != f]
        right = 0
        for i in test:
            near = sorted(train, key=lambda t: distance(items[i], items[t]))[:k]
            votes = {}
            for t in near:
                votes[labels[t]] = votes.get(labels[t], 0) + 1
            best = max(votes.values())
            # A tie goes to the class of the nearest among the tied.
            pick = next(labels[t] for t in near if votes[labels[t]] == best)
            right += pick == labels[i]
        per_fold.append(right / len(test))
    mean = sum(per_fold) / 10
    sd = math.sqrt(sum((a - mean) ** 2 for a in per_fold) / 9)
    return mean, sd

def summary(per_fold):
    mean = sum(per_fold) / len(per_fold)
    sd = math.sqrt(sum((a - mean) ** 2 for a in per_fold) / (len(per_fold) - 1))
    return f"{100 * mean:.2f} % (sd {100 * sd:.2f})"

def centroid_accuracy(distance, items, average):
    # Each class as the mean of its training episodes; nearest mean wins.
    per_fold = []
    for f in range(10):
        means = {cls: average([items[t] for t in range(len(items)) if fold[t] != f and labels[t] == cls])
                 for cls in sorted(set(labels))}
        test = [i for i in range(len(items)) if fold[i] == f]
        right = sum(min(means, key=lambda c: distance(items[i], means[c])) == labels[i] for i in test)
        per_fold.append(right / len(test))
    return summary(per_fold)

def mean_vector(vs):
    return [sum(x) / len(vs) for x in zip(*vs)]

def mean_bag(bs):
    out = {}
    for b in bs:
        for k, v in b.items():
            out[k] = out.get(k, 0) + v / len(bs)
    return out

for name, dist, items, average in (("level curves, Euclidean", euclid, curve, mean_vector),
                                   ("proposition durations (no order), cosine", cosine_distance, bag, mean_bag)):
    for k in (1, 10):
        mean, sd = accuracy(dist, items, k)
        print(f"{name}: {k}-NN {100 * mean:.2f} % (sd {100 * sd:.2f})")
    print(f"{name}: nearest class mean {centroid_accuracy(dist, items, average)}")
