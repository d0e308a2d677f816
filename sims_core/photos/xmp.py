"""XMP packets with Photo Sphere (GPano) pose properties, for tagged copies (SPEC §2.6).

An XMP packet is an APP1 segment that starts with XMP_HEADER; other photo tools read
`GPano:PoseHeadingDegrees`, `PosePitchDegrees` and `PoseRollDegrees` from it. An existing
packet is edited in place of its pose properties only; everything else in it is kept.
"""
from __future__ import annotations

from xml.dom import minidom

XMP_HEADER = b"http://ns.adobe.com/xap/1.0/\x00"
GPANO_NS = "http://ns.google.com/photos/1.0/panorama/"
RDF_NS = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"
POSE = ("PoseHeadingDegrees", "PosePitchDegrees", "PoseRollDegrees")

_XMP_TEMPLATE = (
    '<?xpacket begin="\ufeff" id="W5M0MpCehiHzreSzNTczkc9d"?>\n'
    '<x:xmpmeta xmlns:x="adobe:ns:meta/">\n'
    ' <rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">\n'
    '  <rdf:Description rdf:about=""\n'
    '    xmlns:GPano="http://ns.google.com/photos/1.0/panorama/"\n'
    '{props}/>\n'
    ' </rdf:RDF>\n'
    '</x:xmpmeta>\n'
    '<?xpacket end="w"?>')


def new_packet(values: dict) -> bytes:
    """A fresh XMP packet holding the GPano properties `values` ({name: text})."""
    props = "".join(f'    GPano:{k}="{v}"\n' for k, v in values.items())
    return _XMP_TEMPLATE.format(props=props).encode("utf-8")


def _parse_xmp(packet: bytes):
    if b"<!DOCTYPE" in packet or b"<!ENTITY" in packet:
        raise ValueError("XMP must not hold a document type declaration")
    try:
        doc = minidom.parseString(packet)
    except Exception as e:  # expat raises ExpatError; other errors mean the same here
        raise ValueError(f"XMP is not well-formed XML ({e})") from None
    rdfs = doc.getElementsByTagNameNS(RDF_NS, "RDF")
    if not rdfs:
        raise ValueError("XMP has no rdf:RDF element")
    return doc, rdfs[0]


def _descriptions(rdf):
    return [n for n in rdf.childNodes if n.nodeType == n.ELEMENT_NODE
            and n.namespaceURI == RDF_NS and n.localName == "Description"]


def update_packet(packet: bytes, values: dict) -> bytes:
    """`packet` with its pose properties replaced by `values` ({name: text}); ValueError
    when the packet cannot be read. Everything else in the packet is kept."""
    doc, rdf = _parse_xmp(packet)
    about = ""
    for desc in _descriptions(rdf):
        if desc.hasAttributeNS(RDF_NS, "about") and not about:
            about = desc.getAttributeNS(RDF_NS, "about")
        for name in POSE:
            if desc.hasAttributeNS(GPANO_NS, name):
                desc.removeAttributeNS(GPANO_NS, name)
            for child in list(desc.childNodes):
                if (child.nodeType == child.ELEMENT_NODE and child.namespaceURI == GPANO_NS
                        and child.localName == name):
                    desc.removeChild(child)
        # a description left with nothing but its subject and namespaces goes too
        attrs = [desc.attributes.item(i) for i in range(desc.attributes.length)]
        if all(a.name.startswith("xmlns") or (a.namespaceURI == RDF_NS and a.localName == "about")
               for a in attrs) and not any(c.nodeType == c.ELEMENT_NODE for c in desc.childNodes):
            prev = desc.previousSibling
            rdf.removeChild(desc)
            if prev is not None and prev.nodeType == prev.TEXT_NODE and not prev.data.strip():
                rdf.removeChild(prev)
    prefix = rdf.prefix
    desc = doc.createElementNS(RDF_NS, f"{prefix or 'rdf'}:Description")
    if not prefix:
        desc.setAttribute("xmlns:rdf", RDF_NS)
    desc.setAttributeNS(RDF_NS, f"{prefix or 'rdf'}:about", about)
    desc.setAttribute("xmlns:GPano", GPANO_NS)
    for k, v in values.items():
        desc.setAttributeNS(GPANO_NS, f"GPano:{k}", v)
    last = rdf.lastChild
    indent = last.data if last is not None and last.nodeType == last.TEXT_NODE \
        and not last.data.strip() else None
    rdf.insertBefore(doc.createTextNode("\n  "), last if indent is not None else None)
    rdf.insertBefore(desc, last if indent is not None else None)
    return "\n".join(n.toxml() for n in doc.childNodes).encode("utf-8")


def read_pose(packet: bytes) -> dict:
    """{PoseHeadingDegrees: float, ...} of the pose properties present in an XMP packet."""
    _, rdf = _parse_xmp(packet)
    out = {}
    for desc in _descriptions(rdf):
        for name in POSE:
            text = None
            if desc.hasAttributeNS(GPANO_NS, name):
                text = desc.getAttributeNS(GPANO_NS, name)
            for child in desc.childNodes:
                if (child.nodeType == child.ELEMENT_NODE and child.namespaceURI == GPANO_NS
                        and child.localName == name):
                    text = "".join(c.data for c in child.childNodes if c.nodeType in
                                   (c.TEXT_NODE, c.CDATA_SECTION_NODE))
            if text is not None:
                try:
                    out[name] = float(text)
                except ValueError:
                    pass
    return out
