<!-- matpreview's preview object: principled with every lobe (metal, glass, sheen, clearcoat). -->
<bsdf type="principled">
    <rgb name="base_color" value="0.8, 0.45, 0.2"/>
    <float name="metallic" value="0.3"/>
    <float name="roughness" value="0.35"/>
    <float name="anisotropic" value="0.4"/>
    <float name="spec_trans" value="0.2"/>
    <float name="sheen" value="0.5"/>
    <float name="clearcoat" value="0.6"/>
    <float name="clearcoat_gloss" value="0.8"/>
</bsdf>
