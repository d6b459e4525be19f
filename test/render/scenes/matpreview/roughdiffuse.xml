<!-- matpreview's preview object: Oren-Nayar at alpha 0.6. -->
<bsdf type="roughdiffuse">
    <rgb name="reflectance" value="0.2, 0.6, 0.35"/>
    <float name="alpha" value="0.6"/>
</bsdf>
