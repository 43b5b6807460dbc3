#!/usr/bin/env python3
"""CLIP text fixtures for pdnav-model's tokenizer and text encoder (crates/pdnav-model/tests/fixtures/clip).

Python 3.11, torch 2.15.0 (CPU), transformers 5.27.1, safetensors 0.8.0, and the BPE vocabulary
``bpe_simple_vocab_16e6.txt.gz`` of open-clip-torch 4.3.0 (md5 933b7abbbbde62c36f02f0e6ccde464f;
the same text as the vocabulary bundled in the ``instant-clip-tokenizer`` 0.1.0 crate). Writes

* ``tokens.json``                   Hugging Face ``CLIPTokenizer`` ids and masks for 14 prompts;
* ``tiny_clip_text.safetensors``    a randomised 2-layer, width-8 ``CLIPTextModel`` (token
  embedding stored as F16, everything else F32), under ``CLIPModel``'s ``text_model.*`` names;
* ``tiny_clip_text_expected.json``  its ``last_hidden_state`` (float32, eager attention, eval) for
  7 of the prompts, with and without the padding mask.

The tokens are fully determined. The random weights follow the README's recipe in
``named_parameters()`` order from the global generator after ``torch.manual_seed(20240607)`` (the
README does not spell the order out): ``--check`` tells whether the committed tensors come back;
if not, keep the committed checkpoint and its expected outputs together.

Usage: python3 tools/golden/model/clip.py [--out DIR] [--check] [--bpe FILE] [--only tokens model]
"""
import gzip
import hashlib
import json
import sys
import tempfile
from pathlib import Path

# common.py (the helpers every script here shares) is in tools/golden/, one level up: put that
# folder on sys.path, so that the import works from the repository root or from any other folder.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from common import Fixtures, parser  # noqa: E402

FIXTURES = Fixtures("pdnav-model", "clip")
BPE_MD5 = "933b7abbbbde62c36f02f0e6ccde464f"
N_MERGES = 48894  # 49408 tokens = 256 bytes + 256 bytes</w> + merges + 2 specials

PROMPTS = [
    "This collected by unknown personnel doing walking with asus4 device mounted on handheld in unknown environment with ARCore annotation.",
    "This collected by unknown person doing unknown with unknown device mounted on unknown in unknown environment with unknown annotation.",
    "This collected by unknown personnel doing unknown with unknown device mounted on unknown in unknown environment with unknown annotation.",
    "This collected by unknown person doing walking with unknown device mounted on handheld_speed1 in unknown environment with tango annotation.",
    "This collected by user_3 person doing unknown with unknown device mounted on multi-devices/pocket in Vicon-room environment with Vicon annotation.",
    "This collected by unknown person doing walking with samsung1 device mounted on bag in unknown environment with ARCore annotation.",
    "walking",
    "",
    "A   photo\tof a\ncat!!! It's 2024, isn't it? (x+y)=z; e-mail: a_b@c.d",
    "Héllo wörld café naïve ÅNGSTRÖM",
    "日本語 テキスト and emoji 😀 test",
    " ".join(["walking"] * 100),  # longer than 77 tokens
    "This collected by " + " ".join(f"person{i}" for i in range(60)) + " doing walking.",  # longer
    "x" * 300,  # exactly 77 tokens
]
MODEL_PROMPTS = [0, 1, 3, 4, 6, 7, 11]  # indices into PROMPTS, run through the tiny model (cleaned)
TINY = dict(vocab_size=49408, hidden_size=8, intermediate_size=32, num_hidden_layers=2, num_attention_heads=4,
            max_position_embeddings=77, layer_norm_eps=1e-5, hidden_act="quick_gelu")


# ---------------------------------------------------------------------------------------------

def clean(prompt):
    """The authors' cleaning before tokenising: '_', '-', '/' become spaces."""
    return prompt.replace("_", " ").replace("-", " ").replace("/", " ")


def find_bpe(path):
    if path:
        return Path(path)
    try:
        import open_clip

        return Path(open_clip.__file__).parent / "bpe_simple_vocab_16e6.txt.gz"
    except ImportError:
        sys.exit("pass --bpe FILE (bpe_simple_vocab_16e6.txt.gz) or install open-clip-torch==4.3.0")


def bytes_to_unicode():
    """GPT-2/CLIP's reversible byte -> printable character table, in its order."""
    bs = list(range(ord("!"), ord("~") + 1)) + list(range(ord("¡"), ord("¬") + 1)) + list(range(ord("®"), ord("ÿ") + 1))
    cs = bs[:]
    n = 0
    for b in range(256):
        if b not in bs:
            bs.append(b)
            cs.append(256 + n)
            n += 1
    return dict(zip(bs, [chr(c) for c in cs]))


def tokenizer(bpe_path):
    from transformers import CLIPTokenizer

    raw = bpe_path.read_bytes()
    if bpe_path.suffix == ".gz":
        if hashlib.md5(raw).hexdigest() != BPE_MD5:
            print(f"warning: {bpe_path} md5 differs from {BPE_MD5}")
        raw = gzip.decompress(raw)
    lines = raw.decode("utf-8").split("\n")
    merges = lines[1:N_MERGES + 1]  # line 0 is the file's version header
    byte_symbols = list(bytes_to_unicode().values())
    vocab = byte_symbols + [s + "</w>" for s in byte_symbols]
    vocab += ["".join(m.split()) for m in merges] + ["<|startoftext|>", "<|endoftext|>"]
    assert len(vocab) == 49408
    tmp = Path(tempfile.mkdtemp())
    (tmp / "vocab.json").write_text(json.dumps({t: i for i, t in enumerate(vocab)}, ensure_ascii=False))
    (tmp / "merges.txt").write_text("\n".join(merges) + "\n")
    return CLIPTokenizer(str(tmp / "vocab.json"), str(tmp / "merges.txt"), pad_token="<|endoftext|>")


def make_tokens(tok):
    import transformers

    cleaned = [clean(p) for p in PROMPTS]
    enc = tok(cleaned, padding="max_length", max_length=77, truncation=True)
    out = {
        "tool": f"transformers {transformers.__version__} CLIPTokenizer built from open_clip 4.3.0 bpe_simple_vocab_16e6.txt.gz",
        "call": "tokenizer(cleaned, padding='max_length', max_length=77, truncation=True); cleaned = prompt with '_', '-', '/' replaced by ' '",
        "prompts": PROMPTS,
        "cleaned": cleaned,
        "input_ids": [list(map(int, r)) for r in enc["input_ids"]],
        "attention_mask": [list(map(int, r)) for r in enc["attention_mask"]],
        "untruncated_len": [len(tok(c)["input_ids"]) for c in cleaned],
    }
    return json.dumps(out, indent=0, ensure_ascii=False), out


def make_model(tokens):
    import torch
    import transformers
    from transformers import CLIPTextConfig, CLIPTextModel

    config = CLIPTextConfig(**TINY, bos_token_id=49406, eos_token_id=49407)
    config._attn_implementation = "eager"
    torch.manual_seed(20240607)
    model = CLIPTextModel(config).eval()
    with torch.no_grad():
        for name, p in model.named_parameters():
            if "layer_norm" in name and name.endswith("weight"):
                p.copy_(1 + 0.3 * torch.randn_like(p))      # layer-norm gains 1 + N(0, 0.3²)
            elif name.endswith("bias"):
                p.copy_(0.2 * torch.randn_like(p))          # biases N(0, 0.2²)
            else:
                p.copy_(0.6 * torch.randn_like(p))          # matrices and embeddings N(0, 0.6²)
        emb = model.text_model.embeddings.token_embedding.weight
        emb.copy_(emb.half().float())  # stored as F16; the model runs with the rounded values
    tensors = {k: v.detach().contiguous() for k, v in model.state_dict().items() if "position_ids" not in k}
    key = "text_model.embeddings.token_embedding.weight"
    tensors[key] = tensors[key].half()

    ids = torch.tensor([tokens["input_ids"][i] for i in MODEL_PROMPTS])
    mask = torch.tensor([tokens["attention_mask"][i] for i in MODEL_PROMPTS])
    with torch.no_grad():
        masked = model(input_ids=ids, attention_mask=mask).last_hidden_state
        causal = model(input_ids=ids).last_hidden_state
    rounded = lambda t: [round(float(v), 7) for v in t.reshape(-1)]
    out = {
        "tool": f"transformers {transformers.__version__}, torch {torch.__version__}, CLIPTextModel eager attention, float32, eval",
        "config": TINY,
        "num_parameters": int(sum(p.numel() for p in model.parameters())),
        "prompts": [tokens["cleaned"][i] for i in MODEL_PROMPTS],
        "input_ids": ids.tolist(),
        "attention_mask": mask.tolist(),
        "last_hidden_state_masked": rounded(masked),
        "last_hidden_state_causal": rounded(causal),
    }
    return tensors, json.dumps(out, ensure_ascii=False)


def main():
    p = parser(__doc__, files=True)
    p.add_argument("--bpe", help="bpe_simple_vocab_16e6.txt.gz (default: the installed open_clip's), or the "
                   "same text uncompressed (the instant-clip-tokenizer crate ships it)")
    p.add_argument("--only", nargs="+", choices=["tokens", "model"], default=["tokens", "model"])
    a = p.parse_args()
    text, tokens = make_tokens(tokenizer(find_bpe(a.bpe)))
    if "tokens" in a.only:
        FIXTURES.finish("tokens.json", text, a.out, a.check)
    if "model" in a.only:
        tensors, expected = make_model(tokens)
        FIXTURES.finish_tensors("tiny_clip_text.safetensors", tensors, a.out, a.check, metadata={"format": "pt"})
        FIXTURES.finish("tiny_clip_text_expected.json", expected, a.out, a.check)


if __name__ == "__main__":
    sys.exit(main())
