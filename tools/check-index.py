#!/usr/bin/env python3
"""Opens recordings/index.html in headless Chromium (Debian's `chromium`) and checks that the
page loads from the file system, lists every runnable item of `acoss list` and that every
thumbnail image has loaded (complete, with a natural width). A documented developer check
(README, "Development"); the project itself needs no Python.

    python3 tools/check-index.py [recordings] [path/to/acoss]

Needs: chromium, and the `websocket-client` package (pip install websocket-client).
"""
import json, os, subprocess, sys, tempfile, time, urllib.request

import websocket  # websocket-client

out = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "recordings")
acoss = sys.argv[2] if len(sys.argv) > 2 else "acoss"
index = os.path.join(out, "index.html")
ids = [l.split()[0] for l in subprocess.run([acoss, "list"], capture_output=True, text=True, check=True).stdout.splitlines()
       if "not possible" not in l]
port = 9333
profile = tempfile.mkdtemp()
chrome = subprocess.Popen(
    ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
     "--disable-background-networking", "--disable-component-update", "--disable-sync",
     f"--user-data-dir={profile}", f"--remote-debugging-port={port}", "about:blank"],
    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
try:
    for _ in range(100):
        try:
            tabs = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json"))
            break
        except OSError:
            time.sleep(0.1)
    ws = websocket.create_connection(next(t for t in tabs if t["type"] == "page")["webSocketDebuggerUrl"])
    seq = [0]

    def call(method, **params):
        seq[0] += 1
        ws.send(json.dumps({"id": seq[0], "method": method, "params": params}))
        while True:
            m = json.loads(ws.recv())
            if m.get("id") == seq[0]:
                return m.get("result", {})

    call("Page.enable")
    call("Page.navigate", url="file://" + index)
    state = {}
    for _ in range(300):
        r = call("Runtime.evaluate", returnByValue=True, expression="""({
            ready: document.readyState,
            cards: Array.from(document.querySelectorAll('.card')).map(c => c.id),
            images: document.images.length,
            loaded: Array.from(document.images).filter(i => i.complete && i.naturalWidth > 0).length,
            broken: Array.from(document.images).filter(i => i.complete && i.naturalWidth == 0).map(i => i.src)
        })""")
        state = r["result"]["value"]
        if state["ready"] == "complete" and state["loaded"] + len(state["broken"]) == state["images"]:
            break
        time.sleep(0.1)
    missing = [i for i in ids if i not in state["cards"]]
    print(f"{index}: {len(state['cards'])} items, {state['loaded']}/{state['images']} thumbnails loaded")
    ok = not missing and not state["broken"] and state["loaded"] == state["images"] and state["images"] > 0
    if missing:
        print("missing items:", missing)
    if state["broken"]:
        print("broken thumbnails:", state["broken"])
    sys.exit(0 if ok else 1)
finally:
    chrome.terminate()
